#pragma once
// The toy reach task's settings (envs/toy/toy_env.hpp): a point mass in `dims` dimensions pushed by
// a bounded force towards a target drawn at each reset. The task exists to show, and to test, that
// a task joins sapps through exp/task_registry.cpp alone; it is small enough to learn in seconds.
namespace sapps {

struct ToyConfig {
  long long seed = 0;            // base seed: env i draws its targets from random stream i
  int dims = 2;                  // dimensions of position, velocity, target and action
  int max_steps = 50;            // truncated after this many steps
  double dt = 0.1;               // s per step
  double damping = 0.9;          // v ← damping·v + dt·force each step
  double target_range = 1.0;     // targets and starting points uniform in [−range, range]^dims
  double control_cost = 0.01;    // reward = −‖p − target‖ − control_cost·‖a‖²
};

}  // namespace sapps
