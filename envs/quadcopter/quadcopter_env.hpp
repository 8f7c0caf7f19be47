#pragma once
// The quadcopter hover task (R§7): a Crazyflie asked to climb from 0.1 m to
// 1 m and hold it with vertical-velocity commands at 10 Hz.
//   observation [z, v_prev]: the measured altitude and the last applied (clipped) command;
//   action      [v_z] in m/s, clipped to ±action.bound (or InputError with action.out_of_range=error);
//   reward      −|z − target| at the post-step true altitude;
//   terminated  z ≥ target + ceiling_margin;  truncated  after sim.max_steps steps.
// Thesis mode: z ← z + v·dt, z ← max(z, floor), z ← z + U(−a, a). Realistic mode adds the actuation
// delay, the radio latency, a first-order velocity response and Gaussian sensor noise (see
// QuadcopterConfig::Realistic); its motion over a period is integrated exactly, not by Euler.
// info: height (true z), measured_height, height_error (z − target), velocity (true v_z at the end
// of the step), command (the clipped command of this step), active_command (the one the vehicle is
// following at the end of the step: differs from `command` under delay).
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <vector>

#include "core/rng.hpp"
#include "envs/env.hpp"
#include "envs/quadcopter/quadcopter_config.hpp"

namespace sapps {

class QuadcopterEnv : public Env {
 public:
  // Env `index` of a vector env: its random streams are (seed, 2·index) for the dynamics and
  // (seed, 2·index + 1) for the sensor, seed = config.sim.seed until reset(seed) changes it.
  explicit QuadcopterEnv(const QuadcopterConfig& config, int index = 0);

  const Box& observation_space() const override { return obs_space_; }
  const Box& action_space() const override { return action_space_; }
  void reset(std::optional<uint64_t> seed, std::vector<double>& obs, Info& info) override;
  void step(const std::vector<double>& action, Transition& out) override;

  const QuadcopterConfig& config() const { return config_; }
  double height() const { return z_; }
  double velocity() const { return v_; }
  int episode_step() const { return step_; }

 private:
  void advance_realistic(double command);
  void observe(std::vector<double>& obs, Info& info);

  QuadcopterConfig config_;
  int index_;
  Box obs_space_, action_space_;
  Rng dynamics_rng_, sensor_rng_;
  double z_ = 0, v_ = 0, last_command_ = 0;
  std::deque<double> pending_;  // realistic: commands sent but not yet reached the vehicle, oldest first
  double active_ = 0;           // realistic: the command the vehicle follows now
  int step_ = 0;
};

}  // namespace sapps
