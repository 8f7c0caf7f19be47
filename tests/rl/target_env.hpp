#pragma once
// A 1-D target-reaching task for the PPO tests: the agent sees (target − x) and moves x by 0.2·a,
// a ∈ [−1, 1]; reward −|target − x| per step; 20-step episodes (truncated). From x = 0 with the
// target uniform in [−1, 1], going straight to the target at full speed scores about −0.5, a zero
// action −10, a random one ~−10.
#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "core/rng.hpp"
#include "envs/env.hpp"
#include "envs/vector_env.hpp"
#include "rl/ppo.hpp"

namespace sapps::test {

class TargetEnv : public Env {
 public:
  explicit TargetEnv(int index) : index_(index) {
    obs_ = Box::uniform({1}, -3, 3);
    act_ = Box::uniform({1}, -1, 1);
  }
  const Box& observation_space() const override { return obs_; }
  const Box& action_space() const override { return act_; }
  void reset(std::optional<uint64_t> seed, std::vector<double>& obs, Info& info) override {
    if (seed) rng_ = Rng(*seed, uint64_t(index_));
    target_ = rng_.uniform(-1, 1);
    x_ = 0;
    t_ = 0;
    obs = {target_ - x_};
    info.clear();
  }
  void step(const std::vector<double>& action, Transition& out) override {
    check_action(action, 1);
    x_ += 0.2 * std::clamp(action[0], -1.0, 1.0);
    ++t_;
    out.obs = {target_ - x_};
    out.reward = -std::fabs(target_ - x_);
    out.terminated = false;
    out.truncated = t_ >= 20;
    out.info.clear();
  }

 private:
  int index_;
  Box obs_, act_;
  Rng rng_;
  double target_ = 0, x_ = 0;
  int t_ = 0;
};

// n target envs on one thread.
inline VectorEnv target_envs(int n) {
  std::vector<std::unique_ptr<Env>> envs;
  for (int i = 0; i < n; ++i) envs.push_back(std::make_unique<TargetEnv>(i));
  return VectorEnv(std::move(envs), 1);
}

// Deterministic test episodes on 20 envs of their own, seeded apart from training (777).
inline EvalResult evaluate_target(PolicyView& p) {
  VectorEnv envs = target_envs(20);
  std::vector<double> obs, act;
  std::vector<Info> infos;
  envs.reset(777, obs, infos);
  VectorStep vs;
  double total = 0;
  for (int t = 0; t < 20; ++t) {
    p.mean_actions(obs, 20, act);
    envs.step(act, vs);
    for (double r : vs.rewards) total += r;
    obs = vs.obs;
  }
  EvalResult r;
  r.return_mean = total / 20;
  r.episodes = 20;
  return r;
}

}  // namespace sapps::test
