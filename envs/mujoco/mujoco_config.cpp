#include "envs/mujoco/mujoco_config.hpp"

#include <cmath>
#include <cstdlib>
#include <limits>

#include "core/error.hpp"

#ifndef SAPPS_MUJOCO_MODEL_DIR
#error "SAPPS_MUJOCO_MODEL_DIR must name the shipped models/mujoco directory"
#endif

namespace sapps {

MujocoConfig mujoco_defaults(const std::string& task) {
  MujocoConfig c;
  c.task = task;
  if (task == "halfcheetah") {
    c.frame_skip = 5;
    c.ctrl_cost_weight = 0.1;
    c.reset_noise_scale = 0.1;
  } else if (task == "walker2d") {
    c.frame_skip = 4;
    c.ctrl_cost_weight = 1e-3;
    c.healthy_z_min = 0.8, c.healthy_z_max = 2.0;
    c.healthy_angle_min = -1.0, c.healthy_angle_max = 1.0;
    c.reset_noise_scale = 5e-3;
  } else if (task == "hopper") {
    c.frame_skip = 4;
    c.ctrl_cost_weight = 1e-3;
    c.healthy_z_min = 0.7, c.healthy_z_max = std::numeric_limits<double>::infinity();
    c.healthy_angle_min = -0.2, c.healthy_angle_max = 0.2;
    c.healthy_state_min = -100.0, c.healthy_state_max = 100.0;
    c.reset_noise_scale = 5e-3;
  } else if (task == "ant") {
    c.frame_skip = 5;
    c.ctrl_cost_weight = 0.5;
    c.healthy_z_min = 0.2, c.healthy_z_max = 1.0;
    c.reset_noise_scale = 0.1;
  } else if (task == "swimmer") {
    c.frame_skip = 4;
    c.ctrl_cost_weight = 1e-4;
    c.reset_noise_scale = 0.1;
  } else if (task == "reacher") {
    c.frame_skip = 2;
    c.max_episode_steps = 50;
    c.ctrl_cost_weight = 1.0;
  } else {
    throw ConfigError("mujoco.task", "'" + task + "' is not one of halfcheetah, walker2d, hopper, ant, swimmer, reacher");
  }
  return c;
}

void validate(const MujocoConfig& c) {
  mujoco_defaults(c.task);  // the task name
  if (c.frame_skip < 1) throw ConfigError("mujoco.frame_skip", "must be >= 1, got " + std::to_string(c.frame_skip));
  if (c.max_episode_steps < 1)
    throw ConfigError("mujoco.max_episode_steps", "must be >= 1, got " + std::to_string(c.max_episode_steps));
  auto finite = [](const char* key, double v) {
    if (!std::isfinite(v)) throw ConfigError(key, "must be finite");
  };
  finite("forward_reward_weight", c.forward_reward_weight);
  finite("ctrl_cost_weight", c.ctrl_cost_weight);
  finite("healthy_reward", c.healthy_reward);
  finite("contact_cost_weight", c.contact_cost_weight);
  if (!(c.reset_noise_scale >= 0 && std::isfinite(c.reset_noise_scale)))
    throw ConfigError("mujoco.reset_noise_scale", "must be finite and >= 0");
  // Infinite bounds are allowed (Hopper's z has none above); an empty range is not.
  if (!(c.healthy_z_min <= c.healthy_z_max)) throw ConfigError("mujoco.healthy_z_min", "must be <= mujoco.healthy_z_max");
  if (!(c.healthy_angle_min <= c.healthy_angle_max))
    throw ConfigError("mujoco.healthy_angle_min", "must be <= mujoco.healthy_angle_max");
  if (!(c.healthy_state_min <= c.healthy_state_max))
    throw ConfigError("mujoco.healthy_state_min", "must be <= mujoco.healthy_state_max");
  if (!(c.contact_force_min <= c.contact_force_max))
    throw ConfigError("mujoco.contact_force_min", "must be <= mujoco.contact_force_max");
}

std::string mujoco_model_file(const std::string& task) {
  if (task == "halfcheetah") return "half_cheetah.xml";
  mujoco_defaults(task);  // the task name
  return task + ".xml";
}

std::string mujoco_model_path(const MujocoConfig& c) {
  std::string dir = c.model_dir;
  if (dir.empty()) {
    const char* env = std::getenv("SAPPS_MUJOCO_MODELS");
    dir = env && *env ? env : SAPPS_MUJOCO_MODEL_DIR;
  }
  return dir + "/" + mujoco_model_file(c.task);
}

}  // namespace sapps
