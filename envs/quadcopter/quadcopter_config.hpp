#pragma once
// Every setting of the quadcopter hover environment, with its default, in one typed struct. The
// defaults are the thesis's simulation (R§7.1-7.2): observation [z, v_prev],
// a vertical-velocity action clipped to ±0.2 m/s, 10 Hz, 100-step episodes, reward −|z − 1|, and a
// uniform ±1 cm random walk on the altitude itself. The `realistic` section (off by default) adds
// what the hardware has and the thesis simulation has not: a first-order velocity response, an
// actuation delay, the radio latency and Gaussian sensor noise. Config keys: docs/quadcopter-config.md.
#include <string>

namespace sapps {

struct QuadcopterConfig {
  struct Sim {
    long long seed = 10;   // base seed (the reference seeds numpy with 10): env i uses streams 2i, 2i+1
    double dt = 0.1;       // s per step: 10 Hz (the reference's `lag_factor`, used as the Euler step)
    int max_steps = 100;   // truncated after this many steps
  } sim;

  struct Task {
    double target_height = 1.0;         // m, reward = −|z − target|
    double ceiling_margin = 1.5;        // m, terminated when z ≥ target + margin (2.5 m)
    double floor_height = -0.01;        // m, z ← max(z, floor) before the noise is added
    double initial_height = 0.1;        // m, z0 = initial + U(−spread, spread)
    double initial_height_spread = 0.01;
  } task;

  struct Action {
    double bound = 0.2;                 // m/s, Box [−bound, bound]
    std::string out_of_range = "clip";  // clip (reference) | error (InputError naming the index)
  } action;

  struct Noise {
    double process_spread = 0.01;       // m, z ← z + U(−spread, spread) every step (in the state: a random walk)
    double sensor_sigma = 0.0;          // m, Gaussian noise on the observed z only (0: the reference)
  } noise;

  // Off: the reference's pure kinematics (the command is the velocity at once). On: the command
  // reaches the vehicle after delay_steps·dt + radio_latency and the velocity follows it with
  // time constant velocity_time_constant; the observed z gets Gaussian noise of sensor_sigma.
  struct Realistic {
    bool enabled = false;
    double velocity_time_constant = 0.3; // s, first-order response v' = (u − v)/τ (0: instant)
    int delay_steps = 0;                 // whole control periods of actuation delay
    double radio_latency = 0.004;        // s, Crazyradio PA one-way latency (≈ 4 ms), must be < dt
    double sensor_sigma = 0.01;          // m, replaces noise.sensor_sigma when enabled (1 cm)
  } realistic;
};

// Throws ConfigError naming the first out-of-range key (envs/quadcopter/quadcopter_config_io.cpp: the registry's
// ranges, then quadcopter.radio_latency < quadcopter.dt).
void validate(const QuadcopterConfig& c);

}  // namespace sapps
