#pragma once
// `sapps run`: a deployed policy (deploy/policy.hpp) closing the loop on a config's env at a fixed
// rate: each period the policy acts on the newest observation and the env steps; the next period
// starts at its absolute deadline (a late period is a deadline miss and the loop goes on at once).
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "exp/train_config.hpp"

namespace sapps {

struct PolicyLoopOptions {
  double rate_hz = 1000;  // control periods per second
  int64_t steps = 1000;   // periods to run
  uint64_t seed = 0;
};

// Each period: act() on the newest observation, the env's step, then Policy::prepare() for the next
// period. Returns {steps, episodes, return_mean, rate_hz, achieved_rate_hz, deadline_misses,
// act_p50_us, act_p99_us, prepare_p50_us, prepare_p99_us, period_p50_us, period_p99_us}.
nlohmann::json run_policy_loop(const std::string& policy_file, const TrainConfig& c, const PolicyLoopOptions& o);

}  // namespace sapps
