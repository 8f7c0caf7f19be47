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

}  // namespace sapps
