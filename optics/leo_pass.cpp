#include "optics/leo_pass.hpp"

#include <cmath>
#include <string>

#include "core/error.hpp"

namespace sapps {

namespace {

// Earth-central angle between station and satellite at elevation ε.
double central_angle_at(double elevation, double ratio /* R / (R+H) */) {
  return std::acos(ratio * std::cos(elevation)) - elevation;
}

}  // namespace

LeoPass::LeoPass(const LeoPassParams& p) : p_(p) {
  if (!(p.altitude > 0) || !(p.earth_radius > 0) || !(p.mu > 0))
    throw InputError("LeoPass: altitude, earth_radius and mu must be > 0");
  if (!(p.max_elevation > 0 && p.max_elevation <= 1.5707963267948966))
    throw InputError("LeoPass: max_elevation must be in (0, π/2] rad, got " + std::to_string(p.max_elevation));
  if (!(p.min_elevation >= 0 && p.min_elevation < p.max_elevation))
    throw InputError("LeoPass: min_elevation must be in [0, max_elevation), got " + std::to_string(p.min_elevation));
  const double a = p.earth_radius + p.altitude, ratio = p.earth_radius / a;
  n_ = std::sqrt(p.mu / (a * a * a));
  gamma_min_ = central_angle_at(p.max_elevation, ratio);
  // cos γ(t) = cos γ_min cos(n t) reaches the central angle of min_elevation at the half duration.
  half_duration_ = std::acos(std::cos(central_angle_at(p.min_elevation, ratio)) / std::cos(gamma_min_)) / n_;
}

double LeoPass::central_angle(double t) const { return std::acos(std::cos(gamma_min_) * std::cos(n_ * t)); }

double LeoPass::elevation(double t) const {
  const double g = central_angle(t), ratio = p_.earth_radius / (p_.earth_radius + p_.altitude);
  return std::atan2(std::cos(g) - ratio, std::sin(g));
}

double LeoPass::slant_range(double t) const {
  const double R = p_.earth_radius, a = R + p_.altitude, g = central_angle(t);
  return std::sqrt(R * R + a * a - 2 * R * a * std::cos(g));
}

// Station at (0, 0, R); the orbit's plane tilted by γ_min about the along-track axis x: the
// satellite at a (sin nt, cos nt sin γ_min, cos nt cos γ_min).
void LeoPass::position(double t, double out[3]) const {
  const double a = p_.earth_radius + p_.altitude;
  out[0] = a * std::sin(n_ * t);
  out[1] = a * std::cos(n_ * t) * std::sin(gamma_min_);
  out[2] = a * std::cos(n_ * t) * std::cos(gamma_min_) - p_.earth_radius;
}

double LeoPass::slew_rate(double t) const {
  // ω = |v − (v·û) û| / ρ: the velocity's part across the line of sight over the range.
  const double a = p_.earth_radius + p_.altitude;
  double r[3];
  position(t, r);
  const double v[3] = {a * n_ * std::cos(n_ * t), -a * n_ * std::sin(n_ * t) * std::sin(gamma_min_),
                       -a * n_ * std::sin(n_ * t) * std::cos(gamma_min_)};
  const double rho = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
  const double along = (v[0] * r[0] + v[1] * r[1] + v[2] * r[2]) / rho;
  double across2 = 0;
  for (int i = 0; i < 3; ++i) {
    const double c = v[i] - along * r[i] / rho;
    across2 += c * c;
  }
  return std::sqrt(across2) / rho;
}

}  // namespace sapps
