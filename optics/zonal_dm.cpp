#include "optics/zonal_dm.hpp"

#include <cmath>
#include <string>

#include "core/error.hpp"

namespace sapps {

ZonalDmModel::ZonalDmModel(const Grid& grid, double diameter, const ZonalDmParams& params)
    : grid_(grid), diameter_(diameter), params_(params) {
  if (grid.n <= 0 || !(grid.delta > 0)) throw InputError("ZonalDmModel: empty grid");
  if (!(diameter > 0)) throw ConfigError("zonal_dm.diameter", "must be > 0");
  if (params.actuators_across < 2)
    throw ConfigError("zonal_dm.actuators_across",
                      "must be >= 2, got " + std::to_string(params.actuators_across));
  if (!(params.coupling > 0 && params.coupling < 1))
    throw ConfigError("zonal_dm.coupling",
                      "must be in (0, 1), got " + std::to_string(params.coupling));
  if (!(params.stroke > 0))
    throw ConfigError("zonal_dm.stroke", "must be > 0, got " + std::to_string(params.stroke));
  if (!(params.lag_time_constant >= 0))
    throw ConfigError("zonal_dm.lag_time_constant",
                      "must be >= 0, got " + std::to_string(params.lag_time_constant));

  const int na = params.actuators_across;
  pitch_ = diameter / (na - 1);
  const double keep_r = 0.5 * diameter + 0.5 * pitch_;
  // A small relative slack so that actuators exactly on the keep radius are not lost to rounding.
  const double keep_r2 = keep_r * keep_r * (1 + 1e-12);
  for (int j = 0; j < na; ++j) {
    const double y = -0.5 * diameter + j * pitch_;
    for (int i = 0; i < na; ++i) {
      const double x = -0.5 * diameter + i * pitch_;
      if (x * x + y * y <= keep_r2) {
        act_x_.push_back(x);
        act_y_.push_back(y);
      }
    }
  }

  const int n = grid.n;
  const double r2_aperture = 0.25 * diameter * diameter;  // same rule as circular_aperture
  for (int iy = 0; iy < n; ++iy) {
    const double y = grid.coord(iy);
    for (int ix = 0; ix < n; ++ix) {
      const double x = grid.coord(ix);
      if (!params.aperture_only || x * x + y * y <= r2_aperture) support_.push_back(iy * n + ix);
    }
  }

  // exp(ln(c) (r/p)^2) = exp(a r^2) with a = ln(c)/p^2 (a < 0).
  const double a = std::log(params.coupling) / (pitch_ * pitch_);
  const int npix = int(support_.size());
  const int nact = num_actuators();
  influence_.resize(npix, nact);
  for (int k = 0; k < nact; ++k) {
    for (int p = 0; p < npix; ++p) {
      const int idx = support_[p];
      const double dx = grid.coord(idx % n) - act_x_[k];
      const double dy = grid.coord(idx / n) - act_y_[k];
      influence_(p, k) = std::exp(a * (dx * dx + dy * dy));
    }
  }
}

double ZonalDmModel::influence_at(double r) const {
  const double u = r / pitch_;
  return std::exp(std::log(params_.coupling) * u * u);
}

void ZonalDmModel::surface_on_support(const double* positions, double* out) const {
  Eigen::Map<const Eigen::VectorXd> pos(positions, num_actuators());
  Eigen::Map<Eigen::VectorXd> s(out, influence_.rows());
  s.noalias() = influence_ * pos;
}

void ZonalDmModel::surface(const double* positions, double* surface_full_grid) const {
  const int total = grid_.size();
  if (!params_.aperture_only) {  // support is the whole grid, in order
    surface_on_support(positions, surface_full_grid);
    return;
  }
  Eigen::VectorXd s(influence_.rows());
  surface_on_support(positions, s.data());
  for (int i = 0; i < total; ++i) surface_full_grid[i] = 0.0;
  for (int p = 0; p < int(support_.size()); ++p) surface_full_grid[support_[p]] = s[p];
}

ZonalDmState::ZonalDmState(const ZonalDmModel& model)
    : positions_(Eigen::VectorXd::Zero(model.num_actuators())),
      stroke_(model.params().stroke),
      tau_(model.params().lag_time_constant) {}

void ZonalDmState::reset() {
  positions_.setZero();
  clamped_ = false;
}

bool ZonalDmState::command(const double* commands, double dt) {
  if (!(dt >= 0) || (tau_ > 0 && !(dt > 0)))
    throw InputError("ZonalDmState::command: dt must be > 0 with a lag (>= 0 without), got " +
                     std::to_string(dt));
  const int nact = int(positions_.size());
  // Validate everything before changing the state.
  for (int a = 0; a < nact; ++a)
    if (!std::isfinite(commands[a]))
      throw InputError("ZonalDmState::command: actuator " + std::to_string(a) +
                       " command is not finite (" + std::to_string(commands[a]) + ")");
  // Fraction of the remaining distance covered in dt; 1 when there is no lag.
  const double alpha = tau_ > 0 ? -std::expm1(-dt / tau_) : 1.0;
  bool clamped = false;
  for (int a = 0; a < nact; ++a) {
    double c = commands[a];
    if (c > stroke_) { c = stroke_; clamped = true; }
    if (c < -stroke_) { c = -stroke_; clamped = true; }
    positions_[a] = (alpha == 1.0) ? c : positions_[a] + alpha * (c - positions_[a]);
  }
  clamped_ = clamped;
  return clamped;
}

}  // namespace sapps
