#include "optics/mirror_state.hpp"

#include <cmath>
#include <string>

#include "core/error.hpp"

namespace sapps {

MirrorState::MirrorState(int num_actuators, double lag_time_constant, double stroke)
    : positions_(size_t(num_actuators), 0.0), tau_(lag_time_constant), stroke_(stroke) {
  if (num_actuators < 0) throw InputError("MirrorState: " + std::to_string(num_actuators) + " actuators");
  if (!(lag_time_constant >= 0)) throw InputError("MirrorState: lag time constant must be >= 0");
  if (!(stroke > 0)) throw InputError("MirrorState: stroke must be > 0");
}

void MirrorState::flatten() {
  std::fill(positions_.begin(), positions_.end(), 0.0);
  clamped_ = false;
}

bool MirrorState::command(const double* commands, double dt) {
  if (!(dt >= 0) || (tau_ > 0 && !(dt > 0)))
    throw InputError("mirror command: dt must be > 0 with a lag (>= 0 without), got " + std::to_string(dt));
  // Validate everything before changing the state.
  for (size_t a = 0; a < positions_.size(); ++a)
    if (!std::isfinite(commands[a]))
      throw InputError("mirror command: actuator " + std::to_string(a) + " is not finite (" + std::to_string(commands[a]) + ")");
  // Fraction of the remaining distance covered in dt; 1 when there is no lag.
  const double alpha = tau_ > 0 ? -std::expm1(-dt / tau_) : 1.0;
  bool clamped = false;
  for (size_t a = 0; a < positions_.size(); ++a) {
    double c = commands[a];
    if (c > stroke_) c = stroke_, clamped = true;
    if (c < -stroke_) c = -stroke_, clamped = true;
    positions_[a] = alpha == 1.0 ? c : positions_[a] + alpha * (c - positions_[a]);
  }
  clamped_ = clamped;
  return clamped;
}

}  // namespace sapps
