// sapps env probe: one step from reset with a given action (or the flat mirror), screen frozen.
#include <memory>
#include <sstream>

#include "apps/cli.hpp"
#include "core/error.hpp"
#include "envs/ao_env.hpp"

namespace sapps::cli {
namespace {

std::vector<double> parse_action(const std::string& text) {
  std::vector<double> a;
  std::stringstream ss(text);
  std::string tok;
  int index = 0;
  while (std::getline(ss, tok, ',')) {
    char* end = nullptr;
    const double v = std::strtod(tok.c_str(), &end);
    if (tok.empty() || *end != '\0')
      throw InputError("--action value " + std::to_string(index) + " '" + tok + "' is not a number");
    a.push_back(v);
    ++index;
  }
  return a;
}

struct ProbeOptions {
  ConfigOptions config;
  std::string action;
  bool flat = false;
};

void run_probe(const ProbeOptions& o) {
  AoConfig c = load_config(o.config);
  c.atmosphere.velocity = 0;  // the screen frozen
  c.atmosphere.mode = "quasi_static";
  auto env = make_reset_env(c);
  Transition t;
  if (o.flat) {
    env->step_flat(t);
  } else {
    env->step(parse_action(o.action), t);
  }
  nlohmann::json j;
  j["obs"] = t.obs;
  j["obs_float64"] = env->last_measurement().obs;
  j["coupling"] = t.info.get("coupling");
  j["tilt_error"] = t.info.get("tilt_error");
  j["reward"] = t.reward;
  j["dm_surface_std"] = t.info.get("dm_surface_std");
  j["actuators"] = env->actuators();
  print_json(j);
}

}  // namespace

void add_env_commands(CLI::App& app) {
  auto* env = app.add_subcommand("env", "inspect an environment");
  env->require_subcommand(1);
  auto options = std::make_shared<ProbeOptions>();
  auto* probe = env->add_subcommand("probe", "one step from reset with a given action, screen frozen");
  add_config_options(probe, options->config);
  auto* action = probe->add_option("--action", options->action, "comma-separated action values");
  auto* flat = probe->add_flag("--flat", options->flat, "flatten the mirror (the reference's flat-mirror mode)");
  action->excludes(flat);
  probe->callback([options] {
    if (options->action.empty() && !options->flat) throw InputError("env probe needs --action a1,...,aN or --flat");
    run_probe(*options);
  });
}

}  // namespace sapps::cli
