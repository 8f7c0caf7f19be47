#include "exp/env_presets.hpp"

#include "core/error.hpp"
#include "exp/task_registry.hpp"

namespace sapps {

namespace {

PresetEnvs build(const std::string& name, const std::vector<std::string>& overrides, const std::string& config_dir,
                 int first, int n, int stack) {
  if (stack < 0 || stack > 64) throw ConfigError("stack", "must be in [0, 64], got " + std::to_string(stack));
  return env_preset_task(name).make_preset_envs(name, overrides, config_dir, first, n, stack);
}

}  // namespace

PresetEnv make_preset_env(const std::string& name, const std::vector<std::string>& overrides,
                          const std::string& config_dir, int index, int stack) {
  PresetEnvs p = build(name, overrides, config_dir, index, 1, stack);
  return {std::move(p.envs[0]), p.kind, p.seed, std::move(p.facts)};
}

PresetEnvs make_preset_envs(const std::string& name, const std::vector<std::string>& overrides,
                            const std::string& config_dir, int n, int stack) {
  return build(name, overrides, config_dir, 0, n, stack);
}

}  // namespace sapps
