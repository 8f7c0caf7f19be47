#pragma once
// Helpers of the MuJoCo env tests: envs over the shipped models, scripted actions, the canonical
// models' directory.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "envs/mujoco/mujoco_env.hpp"

namespace sapps::mujoco_test {

inline const std::vector<std::string> kTasks = {"halfcheetah", "walker2d", "hopper", "ant", "swimmer", "reacher"};

inline std::unique_ptr<MujocoEnv> make_env(const MujocoConfig& c, int index = 0, uint64_t seed = 0) {
  return MujocoEnv::create(c, index, seed);
}
inline std::unique_ptr<MujocoEnv> make_env(const std::string& task) { return make_env(mujoco_defaults(task)); }

// A deterministic action sequence that sweeps every actuator, partly outside [-1, 1].
inline std::vector<double> scripted_action(int step, int n, double amplitude = 1.3) {
  std::vector<double> a(n);
  for (int i = 0; i < n; ++i) a[i] = amplitude * std::sin(0.37 * step + 1.1 * i);
  return a;
}

inline std::vector<double> qpos(const MujocoEnv& env) {
  return {env.data()->qpos, env.data()->qpos + env.model()->nq};
}
inline std::vector<double> qvel(const MujocoEnv& env) {
  return {env.data()->qvel, env.data()->qvel + env.model()->nv};
}

// The canonical Gymnasium models (../shared/mujoco-models next to the clone), or "" when absent.
inline std::string shared_models_dir() {
  const std::string dir = SAPPS_SHARED_MODELS;
  return std::filesystem::is_directory(dir) ? dir : "";
}

}  // namespace sapps::mujoco_test
