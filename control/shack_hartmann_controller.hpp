#pragma once
// The Shack-Hartmann integrator baseline (A§10.4): on the atmosphere of the previous step, run
// `iterations` loop iterations a ← (1 − leakage)·a − gain·R·s, with s the slopes of the sensor
// looking through the SH mirror, then set the env's mirror to a. The reference's 2x interaction
// matrix (calibration = "reference") makes its effective gain half the nominal one.
#include <vector>

#include "control/controller.hpp"
#include "core/aligned.hpp"
#include "core/rng.hpp"

namespace sapps {

class ShackHartmannController : public AoController {
 public:
  ShackHartmannController(const AoSystem& system, uint64_t seed);
  std::string name() const override { return "shack-hartmann"; }
  void reset(AoEnv&) override { restart(); }
  void restart();  // the integrator's commands back to zero (a new episode)
  void step(AoEnv& env, Transition& out) override;
  void converge(AoEnv& env, int iterations, Transition& out) override;
  const std::vector<double>& commands() const { return commands_; }
  // The loop's next commands from the env's atmosphere now (its `iterations` iterations), without
  // stepping the env: what step() would set the mirror to (a teacher's label, exp/imitation_teachers).
  const std::vector<double>& next_commands(const AoEnv& env);

 private:
  // The sensor's phase (arrays of Real) and the update; float for the per-lenslet optics (its float32
  // path), double for the reference optics (float64 throughout).
  template <class Real>
  struct Phases {
    AlignedVector<Real> modes;   // [mode][packed pixel], radians per metre of actuator
    AlignedVector<Real> screen, phase;
  };
  template <class Real>
  void iterate_with(Phases<Real>& p, int iterations);
  void iterate(const AoEnv& env, int iterations);
  const AoSystem& system_;
  Rng noise_;
  int num_modes_, num_slopes_, packed_;
  bool float64_;                  // the sensor's reference optics: float64 phases
  std::vector<double> commands_;  // metres per mode
  std::vector<double> screen_, slopes_;
  Phases<float> f_;
  Phases<double> d_;
};

}  // namespace sapps
