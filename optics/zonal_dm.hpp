#pragma once
// A zonal deformable mirror (the physical option; the reference uses a modal DM).
//
// Geometry: actuators on a square actuators_across x actuators_across lattice that spans the
// pupil diameter D exactly, at x_i = -D/2 + i * pitch with pitch = D / (actuators_across - 1),
// so the outermost rows sit on the rim. Actuators farther than D/2 + pitch/2 from the centre
// are dropped: they could only push outside the pupil, while the half-pitch margin keeps the
// ring just outside the rim that shapes the edge pixels. Kept actuators are numbered row by
// row (y outer, x inner), like fields. With 12 across this keeps 112 actuators.
//
// Influence: a Gaussian exp(ln(coupling) * (r / pitch)^2), equal to 1 on its actuator and to
// `coupling` at a nearest neighbour (r = pitch). Surface (metres) = Σ_a positions[a] * IF_a.
// Reflection doubles it to an OPD; that is the caller's business, as for the modal DM.
//
// Stroke and lag (first-order) are the per-env MirrorState's (optics/mirror_state.hpp), configured
// from params(): ZonalDmModel (geometry, influence matrix) is immutable and shared, the positions
// are per env.
#include <Eigen/Dense>
#include <vector>

#include "optics/grid.hpp"

namespace sapps {

struct ZonalDmParams {
  int actuators_across = 12;
  double coupling = 0.15;          // influence at the nearest neighbour, in (0, 1)
  double stroke = 5e-6;            // metres of surface, |command| <= stroke
  bool aperture_only = false;      // influence rows only for aperture pixels (r <= D/2)
};

class ZonalDmModel {
 public:
  // Throws ConfigError for out-of-range parameters (key "zonal_dm.<name>").
  ZonalDmModel(const Grid& grid, double diameter, const ZonalDmParams& params = {});

  int num_actuators() const { return int(act_x_.size()); }
  double pitch() const { return pitch_; }
  const Grid& grid() const { return grid_; }
  double diameter() const { return diameter_; }
  const ZonalDmParams& params() const { return params_; }
  const std::vector<double>& actuator_x() const { return act_x_; }
  const std::vector<double>& actuator_y() const { return act_y_; }

  // Npix x Nact. Row k is grid pixel support_pixels()[k] (all n*n pixels unless aperture_only).
  const Eigen::MatrixXd& influence() const { return influence_; }
  const std::vector<int>& support_pixels() const { return support_; }

  // Influence of one actuator at distance r (metres) from it.
  double influence_at(double r) const;

  // Surface on the full n*n grid (zeros off the support when aperture_only).
  void surface(const double* positions, double* surface_full_grid) const;
  // Surface on the support pixels only (Npix values): influence() * positions.
  void surface_on_support(const double* positions, double* out) const;

 private:
  Grid grid_;
  double diameter_;
  ZonalDmParams params_;
  double pitch_ = 0;
  std::vector<double> act_x_, act_y_;
  std::vector<int> support_;
  Eigen::MatrixXd influence_;
};

}  // namespace sapps
