#include "control/spgd_controller.hpp"

#include <algorithm>

namespace sapps {

SpgdController::SpgdController(const AoSystem& system, uint64_t seed) : system_(system), rng_(seed, 0x5047) {
  u_.assign(system_.action_dim(), 0.0);
  act_.assign(system_.num_actuators(), 0.0);
}

void SpgdController::reset(AoEnv&) { std::fill(u_.begin(), u_.end(), 0.0); }

double SpgdController::metric(AoEnv& env, const std::vector<double>& u) {
  system_.actuators_from_action(u.data(), act_.data());
  env.measure_now(&act_, scratch_);
  return scratch_.info.get("coupling");
}

void SpgdController::iterate(AoEnv& env, int iterations) {
  const auto& c = system_.config().spgd;
  const double bound = system_.config().action.bound;
  std::vector<double> plus(u_.size()), minus(u_.size()), delta(u_.size());
  for (int it = 0; it < iterations; ++it) {
    for (size_t i = 0; i < u_.size(); ++i) {
      delta[i] = (rng_.uniform() < 0.5 ? -1.0 : 1.0) * c.perturbation;
      plus[i] = std::clamp(u_[i] + delta[i], -bound, bound);
      minus[i] = std::clamp(u_[i] - delta[i], -bound, bound);
    }
    const double dj = metric(env, plus) - metric(env, minus);
    for (size_t i = 0; i < u_.size(); ++i)
      u_[i] = std::clamp(u_[i] + c.gain * dj * delta[i], -bound, bound);
  }
}

void SpgdController::step(AoEnv& env, Transition& out) {
  iterate(env, system_.config().spgd.iterations);  // on the previous step's atmosphere
  system_.actuators_from_action(u_.data(), act_.data());
  env.step_actuators(act_, out);
}

void SpgdController::converge(AoEnv& env, int iterations, Transition& out) {
  iterate(env, iterations);
  system_.actuators_from_action(u_.data(), act_.data());
  env.measure_now(&act_, out);
}

}  // namespace sapps
