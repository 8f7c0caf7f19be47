#pragma once
// The record of one epoch that every training loop writes (metrics.jsonl, one JSON object per epoch):
// the epoch and steps, the mean return of the training episodes that ended in it, the loop's own terms
// (losses, ...), the test results when it tested, and the time. Included by rl/*.cpp only.
#include <chrono>
#include <cstdint>
#include <numeric>
#include <vector>

#include <nlohmann/json.hpp>

#include "rl/ppo.hpp"

namespace sapps {

class EpochLog {
 public:
  using Clock = std::chrono::steady_clock;

  // steps_at_start: the steps already done before this process (a resumed run), left out of steps/s.
  explicit EpochLog(int64_t steps_at_start = 0) : start_(Clock::now()), steps_at_start_(steps_at_start) {}

  void episode_ended(double episode_return) { returns_.push_back(episode_return); }

  // epoch, steps, train_return (null when no training episode ended); starts the next epoch's returns.
  nlohmann::json begin(int epoch, int64_t steps) {
    nlohmann::json rec;
    rec["epoch"] = epoch;
    rec["steps"] = steps;
    rec["train_return"] = returns_.empty() ? nlohmann::json(nullptr)
                                           : nlohmann::json(std::accumulate(returns_.begin(), returns_.end(), 0.0) /
                                                            double(returns_.size()));
    returns_.clear();
    return rec;
  }

  static void add_test(nlohmann::json& rec, const EvalResult& e) {
    rec["test_coupling_mean"] = e.coupling_mean;
    rec["test_return"] = e.return_mean;
    rec["test_action_fluctuation"] = e.action_fluctuation;
    rec["test_sm"] = e.smoothness_sm;
  }

  // Seconds since the log began, and this process's env steps per second so far.
  double wall_s() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }
  double steps_per_s(int64_t steps) const {
    const double wall = wall_s();
    return wall > 0 ? double(steps - steps_at_start_) / wall : 0.0;
  }
  void finish(nlohmann::json& rec, int64_t steps) const {
    const double wall = wall_s();
    rec["wall_s"] = wall;
    rec["steps_per_s"] = wall > 0 ? double(steps - steps_at_start_) / wall : 0.0;
  }

 private:
  Clock::time_point start_;
  int64_t steps_at_start_;
  std::vector<double> returns_;
};

}  // namespace sapps
