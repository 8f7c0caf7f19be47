#include "envs/env_presets.hpp"

#include "core/error.hpp"
#include "envs/ao_config_io.hpp"
#include "envs/ao_env.hpp"
#include "envs/frame_stack.hpp"
#include "envs/mujoco_config_io.hpp"
#include "envs/mujoco_env.hpp"
#include "envs/mujoco_model.hpp"
#include "envs/quadcopter_config_io.hpp"
#include "envs/quadcopter_env.hpp"

namespace sapps {

namespace {

// Envs of indices first … first + n − 1 over one model.
PresetEnvs build(const std::string& name, const std::vector<std::string>& overrides, const std::string& config_dir,
                 int first, int n, int stack) {
  if (stack < 0 || stack > 64) throw ConfigError("stack", "must be in [0, 64], got " + std::to_string(stack));
  PresetEnvs p;
  if (name.rfind("mujoco/", 0) == 0) {
    if (stack > 0) throw ConfigError("stack", "frame stacking is for the AO env");
    const MujocoConfig c = load_mujoco_config(name, overrides, config_dir);
    const std::shared_ptr<const MujocoModel> model = MujocoModel::load(mujoco_model_path(c), c.task);
    for (int i = first; i < first + n; ++i) p.envs.push_back(MujocoEnv::create(model, c, i, 0));
    p.kind = "mujoco";
  } else if (name.rfind("quadcopter/", 0) == 0) {
    if (stack > 0) throw ConfigError("stack", "frame stacking is for the AO env");
    const QuadcopterConfig c = load_quadcopter_config(name, overrides, config_dir);
    for (int i = first; i < first + n; ++i) p.envs.push_back(std::make_unique<QuadcopterEnv>(c, i));
    p.kind = "quadcopter";
    p.seed = uint64_t(c.sim.seed);
  } else {
    const AoConfig c = load_ao_config(name, overrides, config_dir);
    const auto system = std::make_shared<const AoSystem>(c);
    for (int i = first; i < first + n; ++i) {
      auto env = AoEnv::create(system, i, uint64_t(c.sim.seed));
      if (stack > 0) {
        p.envs.push_back(std::make_unique<FrameStack>(std::move(env), stack));
      } else {
        p.envs.push_back(std::move(env));
      }
    }
    p.seed = uint64_t(c.sim.seed);
    p.kind = "ao";
  }
  return p;
}

}  // namespace

PresetEnv make_preset_env(const std::string& name, const std::vector<std::string>& overrides,
                          const std::string& config_dir, int index, int stack) {
  PresetEnvs p = build(name, overrides, config_dir, index, 1, stack);
  return {std::move(p.envs[0]), p.kind, p.seed};
}

PresetEnvs make_preset_envs(const std::string& name, const std::vector<std::string>& overrides,
                            const std::string& config_dir, int n, int stack) {
  return build(name, overrides, config_dir, 0, n, stack);
}

}  // namespace sapps
