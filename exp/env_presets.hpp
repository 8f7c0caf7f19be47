#pragma once
// Envs from an env preset name, the way `sapps env`, `bench env` and the Python module read it
// (training runs build theirs in exp/train_envs.cpp from a training config): the task whose kind
// the name starts with ("mujoco/<task>", "quadcopter/<name>", "toy/<name>"; exp/task_registry.hpp),
// anything else an AO preset (thesis, physical, or a .toml file). Overrides are
// "section.name=value"; an env's index is its place in a vector env (its random stream).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "envs/env.hpp"
#include "exp/task_spec.hpp"

namespace sapps {

struct PresetEnv {
  std::unique_ptr<Env> env;
  std::string kind;       // the task's env.kind
  uint64_t seed = 0;      // the preset's own seed (sim.seed, quadcopter.seed, toy.seed); 0 for MuJoCo
  nlohmann::json facts;   // what `bench env` reports beside its times (the AO precision, the MuJoCo task, ...)
};

// One env of index `index`. stack > 0 wraps an AO env in the reference's frame stack
// (envs/ao/frame_stack.hpp).
PresetEnv make_preset_env(const std::string& name, const std::vector<std::string>& overrides,
                          const std::string& config_dir, int index = 0, int stack = 0);

// n envs of indices 0 … n−1 over one model (one AoSystem, one MuJoCo model), as a vector env wants.
PresetEnvs make_preset_envs(const std::string& name, const std::vector<std::string>& overrides,
                            const std::string& config_dir, int n, int stack = 0);

}  // namespace sapps
