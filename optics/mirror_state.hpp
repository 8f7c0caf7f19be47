#pragma once
// The deformable mirror of one env (its mutable part; the shapes are the shared ModalDm or
// ZonalDmModel): positions that follow the commands, modal or zonal alike. Positions are mode
// coefficients (modal) or actuator heights (zonal), metres of surface.
//   stroke: each command is clamped to ±stroke first (a zonal mirror's actuators; +inf: none);
//   lag:    a command held for dt seconds moves each position s ← s + (1 − e^(−dt/τ))·(c − s), a
//           first-order actuator response; τ = 0: the positions are the commands at once.
#include <limits>
#include <vector>

namespace sapps {

class MirrorState {
 public:
  MirrorState() = default;
  MirrorState(int num_actuators, double lag_time_constant,
              double stroke = std::numeric_limits<double>::infinity());

  // Applies one command (num_actuators values) held for dt seconds; returns whether any value was
  // clamped to the stroke. Non-finite values, and dt < 0 (dt <= 0 with a lag), are an InputError
  // naming the index, with the state unchanged.
  bool command(const double* commands, double dt);
  // The flat mirror, at once (also with a lag).
  void flatten();

  const std::vector<double>& positions() const { return positions_; }
  int size() const { return int(positions_.size()); }
  bool clamped() const { return clamped_; }
  double lag_time_constant() const { return tau_; }

 private:
  std::vector<double> positions_;
  double tau_ = 0;
  double stroke_ = std::numeric_limits<double>::infinity();
  bool clamped_ = false;
};

}  // namespace sapps
