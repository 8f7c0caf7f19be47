#include "envs/mujoco/mujoco_env.hpp"

#include <algorithm>
#include <limits>

#include "core/error.hpp"

namespace sapps {

MujocoEnv::MujocoEnv(std::shared_ptr<const MujocoModel> model, const MujocoConfig& config, int index,
                     uint64_t seed, int obs_dim)
    : model_(std::move(model)), config_(config), index_(index), data_(mj_makeData(model_->get())), rng_(seed, index) {
  if (!data_) throw Error("MuJoCo: mj_makeData failed for '" + model_->path() + "'");
  const double inf = std::numeric_limits<double>::infinity();
  obs_space_ = Box::uniform({obs_dim}, -inf, inf, "float64");
  const mjModel* m = model_->get();
  action_space_.shape = {m->nu};
  action_space_.dtype = "float32";
  for (int i = 0; i < m->nu; ++i) {
    action_space_.low.push_back(m->actuator_ctrlrange[2 * i]);
    action_space_.high.push_back(m->actuator_ctrlrange[2 * i + 1]);
  }
}

MujocoEnv::~MujocoEnv() { mj_deleteData(data_); }

void MujocoEnv::reset(std::optional<uint64_t> seed, std::vector<double>& obs, Info& info) {
  if (seed) rng_ = Rng(*seed, index_);
  const mjModel* m = model();
  mj_resetData(m, data_);
  std::vector<double> qpos(data_->qpos, data_->qpos + m->nq), qvel(m->nv, 0.0);
  add_reset_noise(qpos, qvel);
  set_state(qpos, qvel);
  episode_step_ = 0;
  info.clear();
  observe(obs);
}

void MujocoEnv::set_state(const std::vector<double>& qpos, const std::vector<double>& qvel) {
  const mjModel* m = model();
  if (qpos.size() != size_t(m->nq) || qvel.size() != size_t(m->nv))
    throw InputError("set_state: " + std::to_string(qpos.size()) + " qpos and " + std::to_string(qvel.size()) +
                     " qvel values, expected " + std::to_string(m->nq) + " and " + std::to_string(m->nv));
  std::copy(qpos.begin(), qpos.end(), data_->qpos);
  std::copy(qvel.begin(), qvel.end(), data_->qvel);
  mj_forward(m, data_);
}

void MujocoEnv::observe(std::vector<double>& obs) const {
  obs.resize(obs_space_.size());
  write_observation(obs.data());
}

void MujocoEnv::step(const std::vector<double>& action, Transition& out) {
  const mjModel* m = model();
  check_action(action, size_t(m->nu));
  before_step(action);
  // Unclipped: MuJoCo clamps ctrl to ctrlrange itself (every actuator is ctrllimited).
  std::copy(action.begin(), action.end(), data_->ctrl);
  for (int k = 0; k < config_.frame_skip; ++k) mj_step(m, data_);
  // Fills cfrc_ext (Ant's contact forces); does not change the dynamics.
  mj_rnePostConstraint(m, data_);
  out.terminated = false;
  after_step(action, out);
  observe(out.obs);
  ++episode_step_;
  out.truncated = episode_step_ >= config_.max_episode_steps;
}

double MujocoEnv::ctrl_cost(const std::vector<double>& action) const {
  double sum = 0;
  for (double a : action) sum += a * a;
  return config_.ctrl_cost_weight * sum;
}

double MujocoEnv::healthy_reward() const {
  return (config_.terminate_when_unhealthy || healthy()) ? config_.healthy_reward : 0.0;
}

}  // namespace sapps
