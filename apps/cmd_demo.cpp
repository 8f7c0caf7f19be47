// sapps demo: the main job on the embedded default (the thesis environment): one short dynamic
// episode per classical controller on the same atmosphere, with the coupling it reaches.
#include <memory>

#include "apps/cli.hpp"
#include "control/baseline.hpp"
#include "control/controller.hpp"
#include "core/timer.hpp"
#include "envs/ao_config_io.hpp"

namespace sapps::cli {

void add_demo_command(CLI::App& app) {
  struct Options {
    std::vector<std::string> sets;
    int steps = 20;
    long long seed = 1;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("demo", "a short AO episode with the flat mirror and the Shack-Hartmann baseline");
  cmd->add_option("--set", o->sets, "override a key of the embedded default: --set section.key=value");
  cmd->add_option("--steps", o->steps, "steps per controller")->capture_default_str();
  cmd->add_option("--seed", o->seed, "seed of the atmosphere")->capture_default_str();
  cmd->callback([o] {
    AoConfig c;  // the embedded default: the thesis environment
    for (const auto& s : o->sets) apply_override(c, s);
    validate_ao_config(c);
    auto system = std::make_shared<const AoSystem>(c);
    nlohmann::json result;
    result["config"] = "embedded default (thesis)";
    result["velocity"] = c.atmosphere.velocity;
    result["r0"] = c.atmosphere.r0;
    for (const std::string name : {"flat", "shack-hartmann"}) {
      auto env = AoEnv::create(system, 0, uint64_t(o->seed));  // the same atmosphere for both
      auto controller = make_controller(name, *system, uint64_t(o->seed));
      std::vector<double> obs;
      Info info;
      env->reset(uint64_t(o->seed), obs, info);
      controller->reset(*env);
      std::vector<double> couplings;
      Transition t;
      Timer timer;
      for (int s = 0; s < o->steps; ++s) {
        controller->step(*env, t);
        couplings.push_back(t.info.get("coupling"));
      }
      const double us = timer.elapsed_us() / o->steps;
      const SampleStatistics st = describe(couplings);
      std::printf("%-15s coupling mean %.4f  std %.4f  min..max %.4f..%.4f  (%.0f us/step)\n", name.c_str(), st.mean, st.std,
                  *std::min_element(couplings.begin(), couplings.end()), *std::max_element(couplings.begin(), couplings.end()), us);
      result[name] = {{"coupling_mean", st.mean}, {"coupling_std", st.std}, {"steps", o->steps}, {"us_per_step", us}};
    }
    print_json(result);
  });
}

}  // namespace sapps::cli
