#pragma once
// Plain-data options of the MuJoCo locomotion tasks (Gymnasium v4 constructor options, spec
// mujoco-tasks.md). Every member is a bool, int, double or string, so a config registry can bind
// them by name. The defaults of one task come from mujoco_defaults(task); a field a task does not
// use is ignored by it.
#include <string>

namespace sapps {

struct MujocoConfig {
  std::string task = "halfcheetah";  // halfcheetah | walker2d | hopper | ant | swimmer | reacher
  // "" = the shipped models/mujoco (or $SAPPS_MUJOCO_MODELS when set); else a directory holding the
  // canonical file names (half_cheetah.xml, walker2d.xml, hopper.xml, ant.xml, swimmer.xml, reacher.xml).
  std::string model_dir;

  int frame_skip = 5;
  int max_episode_steps = 1000;  // the TimeLimit wrapper: truncated = true on this step since reset

  // Reward weights. Ant-v4 and Reacher-v4 have no forward/ctrl options: their fixed values are the
  // defaults here (Ant forward 1, ctrl 0.5; Reacher ctrl 1).
  double forward_reward_weight = 1.0;
  double ctrl_cost_weight = 0.1;
  double healthy_reward = 1.0;  // walker2d, hopper, ant

  // Health (walker2d, hopper, ant). Walker2d and Hopper compare strictly, Ant inclusively (as v4).
  bool terminate_when_unhealthy = true;
  double healthy_z_min = 0.8, healthy_z_max = 2.0;           // torso height qpos[1] (ant: qpos[2])
  double healthy_angle_min = -1.0, healthy_angle_max = 1.0;  // torso pitch qpos[2] (walker2d, hopper)
  double healthy_state_min = -100.0, healthy_state_max = 100.0;  // hopper: qpos[2:], qvel

  double reset_noise_scale = 0.1;  // reacher: fixed ±0.1 qpos and ±0.005 qvel, as v4
  bool exclude_current_positions_from_observation = true;  // not reacher

  // Ant only.
  bool use_contact_forces = false;
  double contact_cost_weight = 5e-4;
  double contact_force_min = -1.0, contact_force_max = 1.0;
};

// The Gymnasium v4 defaults of `task` (ConfigError on an unknown task).
MujocoConfig mujoco_defaults(const std::string& task);

// Throws ConfigError naming the first key out of range (keys as in the registry: mujoco.frame_skip).
void validate(const MujocoConfig& config);

// The model file of config.task: model_dir, else $SAPPS_MUJOCO_MODELS, else the shipped models.
std::string mujoco_model_path(const MujocoConfig& config);

// The canonical file name of a task's model ("half_cheetah.xml" for halfcheetah, ...).
std::string mujoco_model_file(const std::string& task);

}  // namespace sapps
