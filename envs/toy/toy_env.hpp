#pragma once
// The toy reach task: a point mass at p with velocity v, pushed by a force a ∈ [−1, 1]^dims towards
// a target t drawn at each reset.
//   observation [p − t, v]  (2·dims);  action a, clipped to the box;
//   dynamics    v ← damping·v + dt·a,  p ← p + dt·v;
//   reward      −‖p − t‖ − control_cost·‖a‖² after the step;  truncated after max_steps, never terminated.
// info: distance (‖p − t‖ after the step).
#include <cstdint>
#include <optional>
#include <vector>

#include "core/rng.hpp"
#include "envs/env.hpp"
#include "envs/toy/toy_config.hpp"

namespace sapps {

class ToyEnv : public Env {
 public:
  // Env `index` of a vector env: random stream `index` of `seed` draws its starts and targets.
  ToyEnv(const ToyConfig& config, int index, uint64_t seed);

  const Box& observation_space() const override { return obs_space_; }
  const Box& action_space() const override { return action_space_; }
  void reset(std::optional<uint64_t> seed, std::vector<double>& obs, Info& info) override;
  void step(const std::vector<double>& action, Transition& out) override;

 private:
  double distance() const;
  void observe(std::vector<double>& obs) const;

  ToyConfig config_;
  int index_;
  Box obs_space_, action_space_;
  Rng rng_;
  std::vector<double> position_, velocity_, target_, clipped_;
  int step_ = 0;
};

}  // namespace sapps
