#include "exp/train_envs.hpp"

#include "envs/ao_env.hpp"
#include "envs/frame_stack.hpp"
#include "envs/mujoco_env.hpp"
#include "envs/mujoco_model.hpp"
#include "envs/quadcopter_env.hpp"

namespace sapps {

TrainEnvs::TrainEnvs(const TrainConfig& c) : c_(c) {
  if (c.env.kind == "ao") {
    ao_ = std::make_shared<const AoSystem>(c.ao);
  } else if (c.env.kind == "mujoco") {
    mujoco_ = MujocoModel::load(mujoco_model_path(c.mujoco), c.mujoco.task);
  }
}

std::unique_ptr<Env> TrainEnvs::make(int index, uint64_t seed) const {
  if (ao_) return std::make_unique<FrameStack>(AoEnv::create(ao_, index, seed), c_.env.stack);
  if (mujoco_) return MujocoEnv::create(mujoco_, c_.mujoco, index, seed);
  QuadcopterConfig q = c_.quadcopter;
  q.sim.seed = static_cast<long long>(seed);  // the run's seed, as the other envs
  return std::make_unique<QuadcopterEnv>(q, index);
}

std::vector<std::unique_ptr<Env>> TrainEnvs::make_many(int n, uint64_t seed) const {
  std::vector<std::unique_ptr<Env>> envs;
  for (int i = 0; i < n; ++i) envs.push_back(make(i, seed));
  return envs;
}

int TrainEnvs::stack() const { return ao_ ? c_.env.stack : 0; }
int TrainEnvs::frame_obs_dim() const { return ao_ ? c_.ao.detector.pixels * c_.ao.detector.pixels : 0; }

}  // namespace sapps
