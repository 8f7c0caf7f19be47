#include "envs/env_presets.hpp"

#include "core/error.hpp"
#include "envs/ao_config_io.hpp"
#include "envs/ao_env.hpp"
#include "envs/frame_stack.hpp"
#include "envs/mujoco_config_io.hpp"
#include "envs/mujoco_env.hpp"
#include "envs/quadcopter_config_io.hpp"
#include "envs/quadcopter_env.hpp"

namespace sapps {

PresetEnv make_preset_env(const std::string& name, const std::vector<std::string>& overrides,
                          const std::string& config_dir, int index, int stack) {
  if (stack < 0 || stack > 64) throw ConfigError("stack", "must be in [0, 64], got " + std::to_string(stack));
  PresetEnv p;
  if (name.rfind("mujoco/", 0) == 0) {
    if (stack > 0) throw ConfigError("stack", "frame stacking is for the AO env");
    p.env = MujocoEnv::create(load_mujoco_config(name, overrides, config_dir), index, 0);
    p.kind = "mujoco";
  } else if (name.rfind("quadcopter/", 0) == 0) {
    if (stack > 0) throw ConfigError("stack", "frame stacking is for the AO env");
    const QuadcopterConfig c = load_quadcopter_config(name, overrides, config_dir);
    p.env = std::make_unique<QuadcopterEnv>(c, index);
    p.kind = "quadcopter";
    p.seed = uint64_t(c.sim.seed);
  } else {
    const AoConfig c = load_ao_config(name, overrides, config_dir);
    auto env = AoEnv::create(std::make_shared<const AoSystem>(c), index, uint64_t(c.sim.seed));
    p.seed = uint64_t(c.sim.seed);
    p.kind = "ao";
    if (stack > 0) {
      p.env = std::make_unique<FrameStack>(std::move(env), stack);
    } else {
      p.env = std::move(env);
    }
  }
  return p;
}

}  // namespace sapps
