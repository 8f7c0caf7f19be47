#include "control/oracle_controller.hpp"

#include <Eigen/Dense>
#include <cmath>

#include "core/error.hpp"
#include "optics/zonal_dm.hpp"

namespace sapps {

OracleController::OracleController(const AoSystem& system, bool through_action_space)
    : system_(system), through_action_space_(through_action_space) {
  const auto& ap = system_.aperture();
  for (int p = 0; p < int(ap.size()); ++p)
    if (ap[p] != 0) pixels_.push_back(p);
  const int nm = system_.num_actuators(), np = int(pixels_.size());
  // Mirror phase = k·M·a with k = 2·2π/λ; minimise |φ + k·M·a|² ⇒ a = −(MᵀM)⁻¹Mᵀφ / k.
  Eigen::MatrixXd m(np, nm);
  if (system_.modal_dm()) {
    const auto& modes = system_.modal_dm()->basis().modes;
    for (int j = 0; j < nm; ++j)
      for (int i = 0; i < np; ++i) m(i, j) = modes[j][pixels_[i]];
  } else {
    const auto& inf = system_.zonal_dm()->influence();
    for (int j = 0; j < nm; ++j)
      for (int i = 0; i < np; ++i) m(i, j) = inf(pixels_[i], j);
  }
  const double k = 2 * 2 * M_PI / system_.config().sim.wavelength;
  // Least squares by the normal equations: the modes are few (MᵀM is small) and well conditioned.
  const Eigen::MatrixXd gram = m.transpose() * m;
  const Eigen::MatrixXd pinv = gram.ldlt().solve(m.transpose());
  projector_.resize(size_t(nm) * np);
  for (int j = 0; j < nm; ++j)
    for (int i = 0; i < np; ++i) projector_[size_t(j) * np + i] = -pinv(j, i) / k;
  commands_.assign(nm, 0.0);
  action_.assign(size_t(system_.action_dim()), 0.0);
  mapped_.assign(nm, 0.0);
}

void OracleController::project(const AoEnv& env) {
  env.screen_phase(screen_);
  const int nm = system_.num_actuators(), np = int(pixels_.size());
  for (int j = 0; j < nm; ++j) {
    double s = 0;
    const double* row = projector_.data() + size_t(j) * np;
    for (int i = 0; i < np; ++i) s += row[i] * screen_[pixels_[i]];
    commands_[j] = s;
  }
}

const std::vector<double>& OracleController::action_for(const AoEnv& env) {
  project(env);
  system_.action_from_actuators(commands_.data(), action_.data());
  return action_;
}

const std::vector<double>& OracleController::mirror() {
  if (!through_action_space_) return commands_;
  system_.action_from_actuators(commands_.data(), action_.data());
  system_.actuators_from_action(action_.data(), mapped_.data());
  return mapped_;
}

void OracleController::step(AoEnv& env, Transition& out) {
  env.advance_time();  // the oracle sees the atmosphere it will be scored on
  project(env);
  env.measure_now(&mirror(), out, true);
}

void OracleController::converge(AoEnv& env, int, Transition& out) {
  project(env);
  env.measure_now(&mirror(), out);
}

}  // namespace sapps
