#pragma once
// A task's part of a training configuration: its sections, its starting point, its checks and its
// TOML. Config-only (no env is built here), so that reading a training file does not pull in the
// envs (exp/task_spec.hpp has the rest of a task). One per task, listed in exp/tasks/tasks.def.
#include <string>
#include <vector>

#include "core/config_registry.hpp"
#include "exp/train_config.hpp"

namespace sapps {

class TaskConfig {
 public:
  virtual ~TaskConfig() = default;
  virtual std::string kind() const = 0;  // the value of env.kind
  virtual std::string doc() const = 0;   // one line for env.kind's docs
  // The task's sections, nested into the registry of every key a training file may name.
  virtual void add_keys(ConfigRegistry<TrainConfig>&) const {}
  // Keys read before the others (mujoco.task: the task's defaults depend on it).
  virtual std::vector<std::string> first_keys() const { return {}; }
  // The env's starting point before the file's keys: the AO preset of env.preset, the MuJoCo task's
  // defaults. `first` holds the file's and the overrides' env.* and first_keys() values.
  virtual void start(const TrainConfig& /*first*/, TrainConfig& /*c*/, const std::string& /*config_dir*/) const {}
  virtual void validate(const TrainConfig&) const {}
  virtual std::string to_toml(const TrainConfig&) const { return ""; }
  // The WSL-AO env: the ao network (a frame stack of detector images and actions), the coupling
  // measures and the classical AO controllers apply to this task.
  virtual bool is_ao() const { return false; }
  // The state layout PPO's ao network reads: frames of the stack and observations per frame (0, 0: not stacked).
  virtual int stack(const TrainConfig&) const { return 0; }
  virtual int frame_obs_dim(const TrainConfig&) const { return 0; }
  // False for a physical plant: its episodes cannot be replayed (no --resume), the test episodes fly
  // one after another on its one env, and it is reset after them.
  virtual bool replayable() const { return true; }
  // `sapps report`'s experiment: a name, and the AO wind speed and r0 (negative where there are none).
  struct Experiment {
    std::string name;
    double velocity = -1, r0 = -1;
  };
  virtual Experiment experiment(const TrainConfig&) const { return {kind()}; }
};

// Every task's configuration part, in tasks.def order (exp/task_config_list.cpp).
const std::vector<const TaskConfig*>& task_configs();
// The task of env.kind = `kind`; ConfigError naming env.kind and the known kinds otherwise.
const TaskConfig& task_config(const std::string& kind);
// "ao|mujoco|..." for env.kind's choices, and the docs line listing each task.
std::string task_kind_choices();
std::string task_kind_doc();

}  // namespace sapps
