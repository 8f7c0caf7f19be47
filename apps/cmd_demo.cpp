// sapps demo: the main job on the embedded default. Trains PPO+SAPPS briefly on the thesis AO env at
// 50 m/s (the ao/v50/sapps values, shortened), then prints its test coupling and action fluctuation
// beside the flat mirror and the Shack–Hartmann integrator on the same test screens.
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
// The embedded default: TrainConfig's defaults are the thesis's 50 m/s experiment; SAPPS on, float32
// simulation, and a run of a few minutes instead of 3.84 M steps. At the thesis's learning rate (1e-6)
// nothing is learnt in a few minutes, so the demo uses the short-run settings of REPRODUCTION.md
// (lr 1e-4, no entropy bonus, initial log σ −1.6).
TrainConfig demo_config() {
  TrainConfig c;
  c.regulariser.kind = "sapps";
  c.ppo.lr = 1e-4;
  c.ppo.ent_coef = 0;
  c.network.log_std_init = -1.6;
  c.ao.sim.precision = "float32";
  c.ao.atmosphere.velocity = 50;
  c.train.total_steps = 48000;  // 15 epochs of 3200 steps
  c.train.checkpoint_every_epochs = 5;
  // Two cores (this machine's); fixed rather than detected, so the printed figures are the same on
  // every machine (results depend on learner_threads, not on threads).
  c.train.threads = 2;
  c.train.learner_threads = 2;
  return c;
}
}  // namespace

void add_demo_command(CLI::App& app) {
  struct Options {
    std::vector<std::string> sets;
    long long seed = 1;
    std::string out = "demo-run";
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("demo", "train PPO+SAPPS briefly on the thesis AO env, beside flat mirror and Shack-Hartmann");
  cmd->add_option("--set", o->sets, "override a key of the embedded default: --set section.key=value (train.total_steps=...)");
  cmd->add_option("--seed", o->seed, "seed of the run")->capture_default_str();
  cmd->add_option("--out", o->out, "run folder (replaced if it holds an earlier demo)")->capture_default_str();
  cmd->callback([o] {
    TrainConfig c = demo_config();
    for (const auto& s : o->sets) apply_train_override(c, s);
    validate_train_config(c);
    const uint64_t seed = uint64_t(o->seed);
    if (std::filesystem::exists(o->out + "/checkpoint.pt")) std::filesystem::remove_all(o->out);
    std::printf("training PPO+SAPPS on the thesis AO env at %.0f m/s for %lld steps (seed %llu) ...\n",
                c.ao.atmosphere.velocity, (long long)c.train.total_steps, (unsigned long long)seed);
    std::fflush(stdout);
    const nlohmann::json trained = run_training(c, seed, o->out, false, std::cerr, ::isatty(STDERR_FILENO));
    nlohmann::json result;
    result["config"] = "embedded default (ao/v50/sapps with the short-run settings: lr 1e-4, ent_coef 0, log_std_init -1.6)";
    result["velocity"] = c.ao.atmosphere.velocity;
    result["ppo_sapps"] = {{"coupling_mean", trained["test_coupling_mean"]},
                           {"action_fluctuation", trained["test_action_fluctuation"]},
                           {"steps", trained["steps"]},
                           {"wall_s", trained["wall_s"]}};
    std::printf("%-16s test coupling %.4f  action fluctuation %.4f  (%lld steps, %.0f s)\n", "PPO+SAPPS",
                trained["test_coupling_mean"].get<double>(), trained["test_action_fluctuation"].get<double>(),
                (long long)trained["steps"].get<int64_t>(), trained["wall_s"].get<double>());
    for (const std::string name : {"flat", "shack-hartmann"}) {
      const EvalResult r = evaluate_controller(c, seed, name);
      std::printf("%-16s test coupling %.4f  (same %d test episodes)\n", name.c_str(), r.coupling_mean, r.episodes);
      result[name] = {{"coupling_mean", r.coupling_mean}, {"episodes", r.episodes}};
    }
    print_json(result);
  });
}

}  // namespace sapps::cli
