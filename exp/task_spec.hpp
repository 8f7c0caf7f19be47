#pragma once
// A task (one value of env.kind) as the rest of sapps sees it: its env presets and Gymnasium ids and
// its model factory here, its training sections in exp/task_config.hpp. The CLI, exp/, bench/ and
// Python ask these instead of switching on env.kind (EnvPool's EnvSpec: one spec object per task).
// A TaskModel is the expensive, immutable part of a run's envs (one AoSystem, one compiled MuJoCo
// model), built once and shared; make_env() is cheap. The tasks are listed in exp/tasks/tasks.def;
// adding one is its envs/<task>/ folder, its two files in exp/tasks/ and one line there
// (ARCHITECTURE.md, "Adding a task").
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "envs/env.hpp"
#include "exp/train_config.hpp"

namespace sapps {

class AoSystem;

// Envs of an env preset (`sapps env`, `bench env`, Python): indices first … first + n − 1 over one model.
struct PresetEnvs {
  std::vector<std::unique_ptr<Env>> envs;
  std::string kind;      // the task's env.kind
  uint64_t seed = 0;     // the preset's own seed (sim.seed, quadcopter.seed, toy.seed); 0 for MuJoCo
  nlohmann::json facts = nlohmann::json::object();  // what `bench env` reports beside its times
};

// A Gymnasium id of a task's env preset, e.g. HalfCheetah-v4 → mujoco/halfcheetah.
struct GymId {
  std::string id, preset;
  double seconds_per_step = 0;  // the env's time step (render_fps = 1 / it)
};

class TaskModel {
 public:
  virtual ~TaskModel() = default;
  // Env `index` of a vector env seeded with `seed` (its own random stream), as training steps it.
  virtual std::unique_ptr<Env> make_env(int index, uint64_t seed) const = 0;
  // The same without the AO frame stack (a deployed policy stacks the frames itself).
  virtual std::unique_ptr<Env> make_unstacked(int index, uint64_t seed) const { return make_env(index, seed); }
  // How many envs the task can give at once (a plant is one env).
  virtual int max_envs() const { return 1 << 30; }
  // The AO system, for the classical controllers; nullptr for other tasks.
  virtual std::shared_ptr<const AoSystem> ao_system() const { return nullptr; }
};

class TaskSpec {
 public:
  virtual ~TaskSpec() = default;
  virtual std::string kind() const = 0;  // env.kind, as its TaskConfig's
  // The run's envs: the model built once from a training configuration of this kind.
  virtual std::unique_ptr<const TaskModel> make_model(const TrainConfig& c) const = 0;
  // Env presets named "<kind>/name" are this task's (the AO task also takes every other name).
  virtual bool has_env_presets() const { return true; }
  virtual PresetEnvs make_preset_envs(const std::string& name, const std::vector<std::string>& overrides,
                                      const std::string& config_dir, int first, int n, int stack) const = 0;
  virtual std::vector<GymId> gym_ids() const { return {}; }
};

}  // namespace sapps
