// sapps env probe: one step from reset with a given action (or the flat mirror), screen frozen.
#include <memory>
#include <sstream>

#include "apps/cli.hpp"
#include "core/error.hpp"
#include "envs/ao/ao_env.hpp"
#include "exp/env_presets.hpp"

namespace sapps::cli {
namespace {

// "a1,...,aN": every value a number, no empty value (a trailing or doubled comma names its index).
std::vector<double> parse_action(const std::string& text) {
  std::vector<double> a;
  size_t from = 0;
  for (int index = 0;; ++index) {
    const size_t comma = text.find(',', from);
    const std::string tok = text.substr(from, comma == std::string::npos ? std::string::npos : comma - from);
    char* end = nullptr;
    const double v = std::strtod(tok.c_str(), &end);
    if (tok.empty() || *end != '\0')
      throw InputError("--action value " + std::to_string(index) + " '" + tok + "' is not a number" +
                       (tok.empty() ? " (an empty value: a stray comma?)" : ""));
    a.push_back(v);
    if (comma == std::string::npos) return a;
    from = comma + 1;
  }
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

struct RolloutOptions {
  ConfigOptions config;
  long long seed = 0;
  int steps = 100;
  int stack = 0;
};

// A scripted action a_t[j] = low + (high − low)·((7t + 3j) mod 11)/10: exact in any language, so
// that another implementation (the Python module's tests) can replay it bit for bit.
void scripted_action(const Box& box, int t, std::vector<double>& a) {
  for (size_t j = 0; j < a.size(); ++j) {
    const double frac = double((7 * t + 3 * int(j)) % 11) / 10.0;
    // Rounded on its own (no fused multiply-add), as an interpreter computes it.
    const volatile double scaled = (box.high[j] - box.low[j]) * frac;
    a[j] = box.low[j] + scaled;
  }
}

void run_rollout(const RolloutOptions& o) {
  if (o.seed < 0) throw ConfigError("--seed", "must be >= 0");
  if (o.steps < 1) throw ConfigError("--steps", "must be >= 1");
  PresetEnv p = make_preset_env(o.config.config, o.config.sets, config_dir(), 0, o.stack);
  std::vector<double> obs, action(size_t(p.env->action_space().size()));
  Info info;
  p.env->reset(uint64_t(o.seed), obs, info);
  nlohmann::json j = {{"kind", p.kind}, {"obs0", obs}};
  nlohmann::json all_obs = nlohmann::json::array(), rewards = nlohmann::json::array(), term = nlohmann::json::array(),
                 trunc = nlohmann::json::array();
  Transition t;
  for (int k = 0; k < o.steps; ++k) {
    scripted_action(p.env->action_space(), k, action);
    p.env->step(action, t);
    rewards.push_back(t.reward), term.push_back(t.terminated), trunc.push_back(t.truncated);
    if (t.terminated || t.truncated) p.env->reset(std::nullopt, t.obs, info);
    all_obs.push_back(t.obs);  // after an end: the next episode's first observation
  }
  j["obs"] = all_obs, j["rewards"] = rewards, j["terminated"] = term, j["truncated"] = trunc;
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

  auto r = std::make_shared<RolloutOptions>();
  auto* rollout = env->add_subcommand("rollout", "a scripted rollout as JSON (observations, rewards, ends), to check other bindings");
  rollout->add_option("--config", r->config.config, "env preset: an AO one (thesis, a .toml file), mujoco/TASK or quadcopter/NAME")
      ->capture_default_str();
  rollout->add_option("--set", r->config.sets, "override a key: section.name=value (repeatable)");
  rollout->add_option("--seed", r->seed, "reset seed")->capture_default_str();
  rollout->add_option("--steps", r->steps, "steps (an episode end resets)")->capture_default_str();
  rollout->add_option("--stack", r->stack, "AO frame stack (0: none)")->capture_default_str();
  rollout->callback([r] { run_rollout(*r); });
}

}  // namespace sapps::cli
