// sapps demo: the main job on the embedded default. Trains a detector-only controller — the thesis's
// AO actor, seeing 7 frames of the 25-pixel detector and its own last actions — as the student of the
// oracle (behaviour cloning, then DAgger: the preset ao/imitation/oracle), then prints its test
// coupling beside the flat mirror, the Shack–Hartmann integrator and the oracle on the same 50 test
// screens of the thesis's 50 m/s environment.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "apps/cli.hpp"
#include "exp/train_config_io.hpp"
#include "exp/train_run.hpp"

namespace sapps::cli {

namespace {
// The embedded default: the preset ao/imitation/oracle (configs/ao/imitation/oracle.toml) on both of
// this machine's cores. The thread counts are fixed rather than detected, so the printed figures are
// the same on every machine (env threads never change results; the student's fit is single-threaded).
constexpr const char* kDemoPreset = "ao/imitation/oracle";
TrainConfig demo_config(const std::vector<std::string>& sets) {
  std::vector<std::string> all{"train.threads=2"};
  all.insert(all.end(), sets.begin(), sets.end());
  return load_train_config(kDemoPreset, all, config_dir());
}
}  // namespace

void add_demo_command(CLI::App& app) {
  struct Options {
    std::vector<std::string> sets;
    long long seed = 1;
    std::string out = "demo-run";
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand(
      "demo", "train a detector-only AO controller from the oracle (behaviour cloning + DAgger), beside flat mirror, "
              "Shack-Hartmann and the oracle");
  cmd->add_option("--set", o->sets, "override a key of the embedded default (ao/imitation/oracle): --set section.key=value");
  cmd->add_option("--seed", o->seed, "seed of the run")->capture_default_str();
  cmd->add_option("--out", o->out, "run folder (replaced if it holds an earlier demo)")->capture_default_str();
  cmd->callback([o] {
    const TrainConfig c = demo_config(o->sets);
    const uint64_t seed = uint64_t(o->seed);
    if (std::filesystem::exists(o->out + "/checkpoint.pt")) std::filesystem::remove_all(o->out);
    std::printf("training a detector-only student of the oracle on the thesis AO env at %.0f m/s: behaviour cloning on "
                "%lld teacher steps, then %d DAgger rounds of %lld steps (seed %llu) ...\n",
                c.ao.atmosphere.velocity, (long long)c.imitation.clone_steps, c.imitation.rounds,
                (long long)c.imitation.round_steps, (unsigned long long)seed);
    std::fflush(stdout);
    const nlohmann::json trained = run_training(c, seed, o->out, false, std::cerr, ::isatty(STDERR_FILENO));
    nlohmann::json result;
    result["config"] = std::string("embedded default (") + kDemoPreset + ", train.threads = 2)";
    result["velocity"] = c.ao.atmosphere.velocity;
    result["student"] = {{"coupling_mean", trained["test_coupling_mean"]},
                         {"action_fluctuation", trained["test_action_fluctuation"]},
                         {"steps", trained["steps"]},
                         {"wall_s", trained["wall_s"]}};
    std::printf("%-16s test coupling %.4f  action fluctuation %.4f  (%lld env steps, %.0f s; sees only the detector)\n",
                "student", trained["test_coupling_mean"].get<double>(), trained["test_action_fluctuation"].get<double>(),
                (long long)trained["steps"].get<int64_t>(), trained["wall_s"].get<double>());
    for (const std::string name : {"flat", "shack-hartmann", "oracle"}) {
      const EvalResult r = evaluate_controller(c, seed, name);
      std::printf("%-16s test coupling %.4f  (same %d test episodes)\n", name.c_str(), r.coupling_mean, r.episodes);
      result[name] = {{"coupling_mean", r.coupling_mean}, {"episodes", r.episodes}};
    }
    print_json(result);
  });
}

}  // namespace sapps::cli
