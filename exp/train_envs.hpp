#pragma once
// The envs of a training configuration, whatever env.kind names: its task's model (exp/task_spec.hpp)
// built once, at construction — one AoSystem, one compiled MuJoCo model — and envs made cheaply
// from it. A plant is one env (see exp/tasks/plant_task.cpp).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "envs/env.hpp"
#include "exp/task_spec.hpp"
#include "exp/train_config.hpp"

namespace sapps {

class TrainEnvs {
 public:
  explicit TrainEnvs(const TrainConfig& c);
  // Env `index` of a vector env seeded with `seed` (its own random stream).
  std::unique_ptr<Env> make(int index, uint64_t seed) const { return model_->make_env(index, seed); }
  std::vector<std::unique_ptr<Env>> make_many(int n, uint64_t seed) const;
  // Env `index` without the AO frame stack (a deployed policy stacks the frames itself); the same
  // as make() for the other kinds.
  std::unique_ptr<Env> make_unstacked(int index, uint64_t seed) const { return model_->make_unstacked(index, seed); }
  // The task gives one env only (env.kind = plant): training and the test episodes share it in turn.
  bool is_single_env() const { return model_->max_envs() == 1; }
  // The AO system (env.kind = ao), for the classical controllers; nullptr otherwise.
  std::shared_ptr<const AoSystem> ao_system() const { return model_->ao_system(); }

 private:
  std::string kind_;
  std::unique_ptr<const TaskModel> model_;
};

}  // namespace sapps
