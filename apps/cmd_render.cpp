// sapps render: PNG images of the phase screen, the focal plane and the detector after one step.
#include <memory>

#include "apps/cli.hpp"
#include "core/rng.hpp"
#include "envs/ao/ao_render.hpp"

namespace sapps::cli {

void add_render_command(CLI::App& app) {
  struct Options {
    ConfigOptions config;
    std::string out = "render";
    std::string action;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("render", "write PNG images of the screen, focal plane and detector");
  add_config_options(cmd, o->config);
  cmd->add_option("--out", o->out, "output directory")->capture_default_str();
  cmd->callback([o] {
    const AoConfig c = load_config(o->config);
    auto env = make_reset_env(c);
    Transition t;
    env->step_flat(t);
    const auto paths = render_ao_env(*env, o->out);
    print_json({{"files", paths}, {"coupling", t.info.get("coupling")}});
  });
}

}  // namespace sapps::cli
