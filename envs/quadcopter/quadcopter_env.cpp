#include "envs/quadcopter/quadcopter_env.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "core/error.hpp"

namespace sapps {

QuadcopterEnv::QuadcopterEnv(const QuadcopterConfig& config, int index)
    : config_(config),
      index_(index),
      dynamics_rng_(uint64_t(config.sim.seed), 2 * uint64_t(index)),
      sensor_rng_(uint64_t(config.sim.seed), 2 * uint64_t(index) + 1) {
  validate(config_);
  const double inf = std::numeric_limits<double>::infinity();
  const double b = config_.action.bound;
  obs_space_.shape = {2};
  obs_space_.low = {-inf, -b};
  obs_space_.high = {inf, b};
  action_space_ = Box::uniform({1}, -b, b);
}

void QuadcopterEnv::reset(std::optional<uint64_t> seed, std::vector<double>& obs, Info& info) {
  if (seed) {
    dynamics_rng_ = Rng(*seed, 2 * uint64_t(index_));
    sensor_rng_ = Rng(*seed, 2 * uint64_t(index_) + 1);
  }
  const double s = config_.task.initial_height_spread;
  z_ = config_.task.initial_height + dynamics_rng_.uniform(-s, s);
  v_ = 0;
  last_command_ = 0;
  active_ = 0;
  pending_.clear();
  step_ = 0;
  info.clear();
  observe(obs, info);
}

void QuadcopterEnv::step(const std::vector<double>& action, Transition& out) {
  check_action(action, 1);
  const double b = config_.action.bound;
  double u = action[0];
  if (std::fabs(u) > b) {
    if (config_.action.out_of_range == "error") {
      std::ostringstream msg;
      msg << "action[0] = " << u << " is outside [-" << b << ", " << b << "]";
      throw InputError(msg.str());
    }
    u = std::clamp(u, -b, b);
  }

  if (config_.realistic.enabled) {
    advance_realistic(u);
  } else {
    z_ = z_ + u * config_.sim.dt;  // the reference: forward Euler, the command is the velocity
    v_ = u;
    active_ = u;
  }
  z_ = std::max(z_, config_.task.floor_height);
  const double a = config_.noise.process_spread;
  if (a > 0) z_ += dynamics_rng_.uniform(-a, a);
  last_command_ = u;
  ++step_;

  out.reward = -std::fabs(z_ - config_.task.target_height);
  out.terminated = z_ >= config_.task.target_height + config_.task.ceiling_margin;
  out.truncated = step_ >= config_.sim.max_steps;
  observe(out.obs, out.info);
}

// Over one period the vehicle follows the previous command for radio_latency seconds, then the
// command sent delay_steps periods ago (if any has arrived). Each piece is integrated exactly:
// v(h) = c + (v0 − c)·e^(−h/τ),  Δz = c·h + (v0 − c)·τ·(1 − e^(−h/τ)).
void QuadcopterEnv::advance_realistic(double command) {
  const double tau = config_.realistic.velocity_time_constant;
  auto follow = [&](double c, double h) {
    if (h <= 0) return;
    if (tau <= 0) {
      z_ += c * h;
      v_ = c;
      return;
    }
    const double e = std::exp(-h / tau);
    z_ += c * h + (v_ - c) * tau * (1 - e);
    v_ = c + (v_ - c) * e;
  };
  pending_.push_back(command);
  const double latency = config_.realistic.radio_latency;
  if (int(pending_.size()) > config_.realistic.delay_steps) {
    follow(active_, latency);
    active_ = pending_.front();
    pending_.pop_front();
    follow(active_, config_.sim.dt - latency);
  } else {
    follow(active_, config_.sim.dt);
  }
}

void QuadcopterEnv::observe(std::vector<double>& obs, Info& info) {
  const double sigma = config_.realistic.enabled ? config_.realistic.sensor_sigma : config_.noise.sensor_sigma;
  const double measured = sigma > 0 ? z_ + sigma * sensor_rng_.normal() : z_;
  obs.assign({measured, last_command_});
  info.set("height", z_);
  info.set("measured_height", measured);
  info.set("height_error", z_ - config_.task.target_height);
  info.set("velocity", v_);
  info.set("command", last_command_);
  info.set("active_command", active_);
}

}  // namespace sapps
