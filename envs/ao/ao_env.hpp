#pragma once
// The WSL-AO environment: one env's mutable state over a shared AoSystem (MuJoCo's mjData).
// step(action): action -> mirror, time advances by Δt (frozen flow), the pupil field is read out by
// the fibre and the detector; the observation is the detector image, the reward a weighted
// combination of coupling, tilt error, SSIM and Strehl.
#include <memory>
#include <optional>
#include <vector>

#include "core/rng.hpp"
#include "envs/ao/ao_system.hpp"
#include "envs/env.hpp"
#include "optics/mirror_state.hpp"

namespace sapps {

class AoEnv : public Env {
 public:
  // Env `index` of a vector env built from `seed`: its random streams are (seed, index).
  static std::unique_ptr<AoEnv> create(std::shared_ptr<const AoSystem> system, int index = 0, uint64_t seed = 0);

  const Box& observation_space() const override { return obs_space_; }
  const Box& action_space() const override { return action_space_; }
  const AoSystem& system() const { return *system_; }

  // The mirror set directly in metres (per mode or per actuator), bypassing the action mapping:
  // used by the classical controllers. Advances time like step().
  virtual void step_actuators(const std::vector<double>& actuators, Transition& out) = 0;
  // The reference's flat-mirror branch: the mirror flattened, the action ignored.
  virtual void step_flat(Transition& out) = 0;
  // The two halves of a step, for controllers that look at the atmosphere of the coming step.
  virtual void advance_time() = 0;
  // Measures with the mirror set to `actuators` (null: flat) without advancing time; count_step
  // makes it the end of a step (episode counter, truncation) after advance_time().
  virtual void measure_now(const std::vector<double>* actuators, Transition& out, bool count_step = false) = 0;

  // Current screen (radians at sim.wavelength, full grid), and replacing it (for fixed-screen studies).
  virtual void screen_phase(std::vector<double>& out) const = 0;
  virtual void set_screen(const std::vector<double>& phase) = 0;
  // Draws a new independent screen from the env's stream (as the reference's layer.reset(True)).
  virtual void new_screen() = 0;

  // The mirror's positions now (mode coefficients or actuator heights, metres).
  const std::vector<double>& actuators() const { return mirror_.positions(); }
  const AoMeasurement& last_measurement() const { return last_; }
  double time() const { return time_; }
  int index() const { return index_; }

 protected:
  AoEnv(std::shared_ptr<const AoSystem> system, int index, uint64_t seed);
  void finish_transition(Transition& out, bool count_step);
  void quantise(const std::vector<double>& obs, std::vector<double>& out) const;
  std::vector<double> clip_action(const std::vector<double>& action) const;
  uint64_t screen_stream() const;  // the screen's random stream of this env (atmosphere.screens)
  // The atmosphere's own diagnostics of a step (a pass's elevation, the layers' r0), if any.
  virtual void atmosphere_info(Info&) const {}

  std::shared_ptr<const AoSystem> system_;
  int index_;
  Box obs_space_, action_space_;
  enum class ObsDtype { float16, float32, float64 } obs_dtype_ = ObsDtype::float64;  // observation.dtype
  bool refuse_out_of_range_ = false;  // action.out_of_range = error (else clip)
  DetectorNoise noise_;  // inactive unless detector.type = pixel with shot or read noise
  mutable Rng screen_rng_;  // mutable: the first screen is drawn on first use
  Rng noise_rng_;
  MirrorState mirror_;  // the mirror's positions: the commands through stroke and lag (dm.lag_time_constant)
  AoMeasurement last_;
  double time_ = 0;
  int episode_step_ = 0;
};

}  // namespace sapps
