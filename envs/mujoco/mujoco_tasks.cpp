// The per-task part of the six Gymnasium v4 MuJoCo tasks (M§3): observation,
// reward terms and info keys, health rule, reset noise.
#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "envs/mujoco/mujoco_env.hpp"

namespace sapps {
namespace {

double clip(double v, double lo, double hi) { return std::min(std::max(v, lo), hi); }
double squared_norm(const std::vector<double>& a) {
  double s = 0;
  for (double v : a) s += v * v;
  return s;
}

// HalfCheetah, Walker2d and Hopper: forward progress of rootx (qpos[0]); observation qpos[1:]
// (qpos[0:] with x), then qvel, clipped to ±10 for Walker2d and Hopper.
class PlanarRunner : public MujocoEnv {
 public:
  PlanarRunner(std::shared_ptr<const MujocoModel> model, const MujocoConfig& c, int index, uint64_t seed)
      : MujocoEnv(model, c, index, seed,
                  model->get()->nq - (c.exclude_current_positions_from_observation ? 1 : 0) + model->get()->nv),
        clip_velocity_(c.task != "halfcheetah") {}

 protected:
  void write_observation(double* obs) const override {
    const int skip = config_.exclude_current_positions_from_observation ? 1 : 0;
    for (int i = skip; i < model()->nq; ++i) *obs++ = data_->qpos[i];
    for (int i = 0; i < model()->nv; ++i) *obs++ = clip_velocity_ ? clip(data_->qvel[i], -10, 10) : data_->qvel[i];
  }
  void before_step(const std::vector<double>&) override { x_before_ = data_->qpos[0]; }
  double x_velocity() const { return (data_->qpos[0] - x_before_) / dt(); }
  const bool clip_velocity_;
  double x_before_ = 0;
};

class HalfCheetah : public PlanarRunner {
 public:
  using PlanarRunner::PlanarRunner;

 protected:
  void add_reset_noise(std::vector<double>& qpos, std::vector<double>& qvel) override {
    const double s = config_.reset_noise_scale;
    for (double& q : qpos) q += rng_.uniform(-s, s);
    for (double& v : qvel) v = s * rng_.normal();
  }
  void after_step(const std::vector<double>& action, Transition& out) override {
    const double forward = config_.forward_reward_weight * x_velocity(), ctrl = ctrl_cost(action);
    out.reward = forward - ctrl;
    out.info.set("x_position", data_->qpos[0]);
    out.info.set("x_velocity", x_velocity());
    out.info.set("reward_run", forward);
    out.info.set("reward_ctrl", -ctrl);
  }
};

// Walker2d and Hopper: uniform reset noise on qpos and qvel, a healthy term and termination.
class Biped : public PlanarRunner {
 public:
  using PlanarRunner::PlanarRunner;

 protected:
  void add_reset_noise(std::vector<double>& qpos, std::vector<double>& qvel) override {
    const double s = config_.reset_noise_scale;
    for (double& q : qpos) q += rng_.uniform(-s, s);
    for (double& v : qvel) v += rng_.uniform(-s, s);
  }
  void after_step(const std::vector<double>& action, Transition& out) override {
    out.reward = config_.forward_reward_weight * x_velocity() + healthy_reward() - ctrl_cost(action);
    out.terminated = terminated();
    out.info.set("x_position", data_->qpos[0]);
    out.info.set("x_velocity", x_velocity());
  }
};

class Walker2d : public Biped {
 public:
  using Biped::Biped;
  // Strict bounds on torso height and pitch; NaN fails them.
  bool healthy() const override {
    const double z = data_->qpos[1], angle = data_->qpos[2];
    return config_.healthy_z_min < z && z < config_.healthy_z_max && config_.healthy_angle_min < angle &&
           angle < config_.healthy_angle_max;
  }
};

class Hopper : public Biped {
 public:
  using Biped::Biped;
  // Strict bounds: qpos[2:] and all of qvel (unclipped), torso height, torso pitch.
  bool healthy() const override {
    auto in_state_range = [&](double v) { return config_.healthy_state_min < v && v < config_.healthy_state_max; };
    for (int i = 2; i < model()->nq; ++i)
      if (!in_state_range(data_->qpos[i])) return false;
    for (int i = 0; i < model()->nv; ++i)
      if (!in_state_range(data_->qvel[i])) return false;
    const double z = data_->qpos[1], angle = data_->qpos[2];
    return config_.healthy_z_min < z && z < config_.healthy_z_max && config_.healthy_angle_min < angle &&
           angle < config_.healthy_angle_max;
  }
};

class Ant : public MujocoEnv {
 public:
  Ant(std::shared_ptr<const MujocoModel> model, const MujocoConfig& c, int index, uint64_t seed)
      : MujocoEnv(model, c, index, seed,
                  model->get()->nq - (c.exclude_current_positions_from_observation ? 2 : 0) + model->get()->nv +
                      (c.use_contact_forces ? 6 * model->get()->nbody : 0)),
        torso_(model->body("torso")) {}

  // Finite state and inclusive bounds on the torso height.
  bool healthy() const override {
    for (int i = 0; i < model()->nq; ++i)
      if (!std::isfinite(data_->qpos[i])) return false;
    for (int i = 0; i < model()->nv; ++i)
      if (!std::isfinite(data_->qvel[i])) return false;
    const double z = data_->qpos[2];
    return config_.healthy_z_min <= z && z <= config_.healthy_z_max;
  }

 protected:
  // All 7 free-joint entries get noise; mj_forward then normalises the quaternion in qpos.
  void add_reset_noise(std::vector<double>& qpos, std::vector<double>& qvel) override {
    const double s = config_.reset_noise_scale;
    for (double& q : qpos) q += rng_.uniform(-s, s);
    for (double& v : qvel) v = s * rng_.normal();
  }
  void write_observation(double* obs) const override {
    const int skip = config_.exclude_current_positions_from_observation ? 2 : 0;
    for (int i = skip; i < model()->nq; ++i) *obs++ = data_->qpos[i];
    for (int i = 0; i < model()->nv; ++i) *obs++ = data_->qvel[i];
    if (config_.use_contact_forces)  // every body, world row included; torque (3) then force (3)
      for (int i = 0; i < 6 * model()->nbody; ++i) *obs++ = contact_force(i);
  }
  // The torso body frame origin (xpos), read right after stepping: it lags qpos (M§1.4).
  void before_step(const std::vector<double>&) override {
    x_before_ = data_->xpos[3 * torso_];
    y_before_ = data_->xpos[3 * torso_ + 1];
  }
  void after_step(const std::vector<double>& action, Transition& out) override {
    const double x = data_->xpos[3 * torso_], y = data_->xpos[3 * torso_ + 1];
    const double vx = (x - x_before_) / dt(), vy = (y - y_before_) / dt();
    const double forward = config_.forward_reward_weight * vx, survive = healthy_reward(), ctrl = ctrl_cost(action);
    double costs = ctrl;
    out.info.set("reward_forward", forward);
    out.info.set("reward_ctrl", -ctrl);
    out.info.set("reward_survive", survive);
    out.info.set("x_position", x);
    out.info.set("y_position", y);
    out.info.set("distance_from_origin", std::hypot(x, y));
    out.info.set("x_velocity", vx);
    out.info.set("y_velocity", vy);
    out.info.set("forward_reward", forward);
    if (config_.use_contact_forces) {
      double sum = 0;
      for (int i = 0; i < 6 * model()->nbody; ++i) sum += contact_force(i) * contact_force(i);
      const double contact = config_.contact_cost_weight * sum;
      costs += contact;
      out.info.set("reward_ctrl", -contact);  // v4 overwrites the ctrl entry (M§3.4)
    }
    out.reward = forward + survive - costs;
    out.terminated = terminated();
  }

 private:
  double contact_force(int i) const {
    return clip(data_->cfrc_ext[i], config_.contact_force_min, config_.contact_force_max);
  }
  int torso_;
  double x_before_ = 0, y_before_ = 0;
};

class Swimmer : public MujocoEnv {
 public:
  Swimmer(std::shared_ptr<const MujocoModel> model, const MujocoConfig& c, int index, uint64_t seed)
      : MujocoEnv(model, c, index, seed,
                  model->get()->nq - (c.exclude_current_positions_from_observation ? 2 : 0) + model->get()->nv) {}

 protected:
  void add_reset_noise(std::vector<double>& qpos, std::vector<double>& qvel) override {
    const double s = config_.reset_noise_scale;
    for (double& q : qpos) q += rng_.uniform(-s, s);
    for (double& v : qvel) v += rng_.uniform(-s, s);
  }
  void write_observation(double* obs) const override {
    const int skip = config_.exclude_current_positions_from_observation ? 2 : 0;
    for (int i = skip; i < model()->nq; ++i) *obs++ = data_->qpos[i];
    for (int i = 0; i < model()->nv; ++i) *obs++ = data_->qvel[i];
  }
  void before_step(const std::vector<double>&) override {
    x_before_ = data_->qpos[0];
    y_before_ = data_->qpos[1];
  }
  void after_step(const std::vector<double>& action, Transition& out) override {
    const double x = data_->qpos[0], y = data_->qpos[1];
    const double vx = (x - x_before_) / dt(), vy = (y - y_before_) / dt();
    const double forward = config_.forward_reward_weight * vx, ctrl = ctrl_cost(action);
    out.reward = forward - ctrl;
    out.info.set("reward_fwd", forward);
    out.info.set("reward_ctrl", -ctrl);
    out.info.set("x_position", x);
    out.info.set("y_position", y);
    out.info.set("distance_from_origin", std::hypot(x, y));
    out.info.set("x_velocity", vx);
    out.info.set("y_velocity", vy);
    out.info.set("forward_reward", forward);
  }

 private:
  double x_before_ = 0, y_before_ = 0;
};

class Reacher : public MujocoEnv {
 public:
  Reacher(std::shared_ptr<const MujocoModel> model, const MujocoConfig& c, int index, uint64_t seed)
      : MujocoEnv(model, c, index, seed, 11), fingertip_(model->body("fingertip")), target_(model->body("target")) {}

 protected:
  // v4's fixed noise: ±0.1 on qpos, a goal drawn in the disc of radius 0.2 (rejection), ±0.005 on
  // the arm's qvel; the target does not move.
  void add_reset_noise(std::vector<double>& qpos, std::vector<double>& qvel) override {
    for (double& q : qpos) q += rng_.uniform(-0.1, 0.1);
    double gx, gy;
    do {
      gx = rng_.uniform(-0.2, 0.2);
      gy = rng_.uniform(-0.2, 0.2);
    } while (!(std::hypot(gx, gy) < 0.2));
    qpos[2] = gx, qpos[3] = gy;
    for (double& v : qvel) v += rng_.uniform(-0.005, 0.005);
    qvel[2] = qvel[3] = 0;
  }
  void write_observation(double* obs) const override {
    const double* q = data_->qpos;
    *obs++ = std::cos(q[0]), *obs++ = std::cos(q[1]);
    *obs++ = std::sin(q[0]), *obs++ = std::sin(q[1]);
    *obs++ = q[2], *obs++ = q[3];
    *obs++ = data_->qvel[0], *obs++ = data_->qvel[1];
    for (int k = 0; k < 3; ++k) *obs++ = data_->xpos[3 * fingertip_ + k] - data_->xpos[3 * target_ + k];
  }
  // The reward is computed from the state before simulating (M§3.6).
  void before_step(const std::vector<double>& action) override {
    double d2 = 0;
    for (int k = 0; k < 3; ++k) {
      const double d = data_->xpos[3 * fingertip_ + k] - data_->xpos[3 * target_ + k];
      d2 += d * d;
    }
    reward_dist_ = -std::sqrt(d2);
    reward_ctrl_ = -config_.ctrl_cost_weight * squared_norm(action);
  }
  void after_step(const std::vector<double>&, Transition& out) override {
    out.reward = reward_dist_ + reward_ctrl_;
    out.info.set("reward_dist", reward_dist_);
    out.info.set("reward_ctrl", reward_ctrl_);
  }

 private:
  int fingertip_, target_;
  double reward_dist_ = 0, reward_ctrl_ = 0;
};

}  // namespace

std::unique_ptr<MujocoEnv> MujocoEnv::create(std::shared_ptr<const MujocoModel> model, const MujocoConfig& config,
                                             int index, uint64_t seed) {
  validate(config);
  if (model->task() != config.task)
    throw ConfigError("task", "'" + config.task + "' given a model loaded for '" + model->task() + "'");
  const std::string& t = config.task;
  if (t == "halfcheetah") return std::make_unique<HalfCheetah>(model, config, index, seed);
  if (t == "walker2d") return std::make_unique<Walker2d>(model, config, index, seed);
  if (t == "hopper") return std::make_unique<Hopper>(model, config, index, seed);
  if (t == "ant") return std::make_unique<Ant>(model, config, index, seed);
  if (t == "swimmer") return std::make_unique<Swimmer>(model, config, index, seed);
  return std::make_unique<Reacher>(model, config, index, seed);
}

std::unique_ptr<MujocoEnv> MujocoEnv::create(const MujocoConfig& config, int index, uint64_t seed) {
  validate(config);
  return create(MujocoModel::load(mujoco_model_path(config), config.task), config, index, seed);
}

}  // namespace sapps
