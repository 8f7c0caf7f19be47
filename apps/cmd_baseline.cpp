// sapps baseline: coupling statistics of a classical controller over independent static screens.
#include <memory>

#include "apps/cli.hpp"
#include "control/baseline.hpp"
#include "core/error.hpp"

namespace sapps::cli {

void add_baseline_command(CLI::App& app) {
  struct Options {
    ConfigOptions config;
    std::string controller = "flat";
    int screens = 200;
    long long seed = 0;
    int iterations = 0;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("baseline", "coupling statistics of a classical controller over static screens");
  add_config_options(cmd, o->config);
  cmd->add_option("--controller", o->controller, "flat|shack-hartmann|spgd|oracle|oracle-action (the oracle's mirror asked for through the RL action space)")->capture_default_str();
  cmd->add_option("--screens", o->screens, "number of independent screens")->capture_default_str();
  cmd->add_option("--seed", o->seed, "seed of the screens and of the controller's noise")->capture_default_str();
  cmd->add_option("--iterations", o->iterations, "loop iterations per screen (0: the config's per-step count)");
  cmd->callback([o] {
    AoConfig c = load_config(o->config);
    c.atmosphere.mode = "quasi_static";  // each screen is frozen
    c.atmosphere.velocity = 0;
    if (o->screens < 1) throw ConfigError("--screens", "must be >= 1");
    const AoSystem system(c);
    const BaselineResult r = run_baseline(system, o->controller, o->screens, uint64_t(o->seed), o->iterations);
    print_json({{"controller", o->controller},
                {"coupling_mean", r.coupling.mean},
                {"coupling_std", r.coupling.std},
                {"coupling_p10", r.coupling.p10},
                {"coupling_p50", r.coupling.p50},
                {"coupling_p90", r.coupling.p90},
                {"coupling_standard_error", r.coupling.standard_error},
                {"n", r.coupling.n}});
  });
}

}  // namespace sapps::cli
