#include "envs/toy/toy_env.hpp"

#include <algorithm>
#include <cmath>

namespace sapps {

ToyEnv::ToyEnv(const ToyConfig& config, int index, uint64_t seed)
    : config_(config),
      index_(index),
      obs_space_(Box::uniform({2 * config.dims}, -HUGE_VAL, HUGE_VAL)),
      action_space_(Box::uniform({config.dims}, -1.0, 1.0)),
      rng_(seed, uint64_t(index)),
      position_(size_t(config.dims), 0.0),
      velocity_(size_t(config.dims), 0.0),
      target_(size_t(config.dims), 0.0),
      clipped_(size_t(config.dims), 0.0) {}

double ToyEnv::distance() const {
  double d2 = 0;
  for (size_t i = 0; i < position_.size(); ++i) d2 += (position_[i] - target_[i]) * (position_[i] - target_[i]);
  return std::sqrt(d2);
}

void ToyEnv::observe(std::vector<double>& obs) const {
  const size_t n = position_.size();
  obs.resize(2 * n);
  for (size_t i = 0; i < n; ++i) obs[i] = position_[i] - target_[i], obs[n + i] = velocity_[i];
}

void ToyEnv::reset(std::optional<uint64_t> seed, std::vector<double>& obs, Info& info) {
  if (seed) rng_ = Rng(*seed, uint64_t(index_));
  const double r = config_.target_range;
  for (size_t i = 0; i < position_.size(); ++i) {
    position_[i] = rng_.uniform(-r, r);
    target_[i] = rng_.uniform(-r, r);
    velocity_[i] = 0;
  }
  step_ = 0;
  observe(obs);
  info.clear();
  info.set("distance", distance());
}

void ToyEnv::step(const std::vector<double>& action, Transition& out) {
  check_action(action, position_.size());
  double effort = 0;
  for (size_t i = 0; i < position_.size(); ++i) {
    clipped_[i] = std::clamp(action[i], -1.0, 1.0);
    effort += clipped_[i] * clipped_[i];
    velocity_[i] = config_.damping * velocity_[i] + config_.dt * clipped_[i];
    position_[i] += config_.dt * velocity_[i];
  }
  ++step_;
  observe(out.obs);
  const double d = distance();
  out.reward = -d - config_.control_cost * effort;
  out.terminated = false;
  out.truncated = step_ >= config_.max_steps;
  out.info.clear();
  out.info.set("distance", d);
}

}  // namespace sapps
