#include "exp/train_envs.hpp"

#include "core/error.hpp"
#include "exp/task_registry.hpp"

namespace sapps {

TrainEnvs::TrainEnvs(const TrainConfig& c) : kind_(c.env.kind), model_(task_spec(c.env.kind).make_model(c)) {}

std::vector<std::unique_ptr<Env>> TrainEnvs::make_many(int n, uint64_t seed) const {
  if (n > model_->max_envs())
    throw InputError("env.kind = " + kind_ + " gives " + std::to_string(model_->max_envs()) + " env(s): " +
                     std::to_string(n) + " asked for (train.envs must be at most that)");
  std::vector<std::unique_ptr<Env>> envs;
  for (int i = 0; i < n; ++i) envs.push_back(make(i, seed));
  return envs;
}

}  // namespace sapps
