#include "exp/policy_loop.hpp"

#include <time.h>

#include <algorithm>
#include <chrono>

#include "core/error.hpp"
#include "deploy/policy.hpp"
#include "exp/train_envs.hpp"

namespace sapps {

namespace {

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, size_t(q * double(v.size())));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

int64_t now_ns() {
  timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return int64_t(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

}  // namespace

nlohmann::json run_policy_loop(const std::string& policy_file, const TrainConfig& c, const PolicyLoopOptions& o) {
  // Below 1 Hz a loop of --steps periods would sit for hours (1e-9 Hz: one period per 32 years).
  if (!(o.rate_hz >= 1 && o.rate_hz <= 1e6)) throw ConfigError("--rate-hz", "must be in [1, 1e6]");
  if (o.steps < 1) throw ConfigError("--steps", "must be >= 1");
  Policy policy = Policy::load(policy_file);
  const std::unique_ptr<Env> env = TrainEnvs(c).make_unstacked(0, o.seed);
  if (env->observation_space().size() != policy.obs_dim() || env->action_space().size() != policy.action_dim())
    throw InputError(policy_file + ": the policy reads " + std::to_string(policy.obs_dim()) + " observations and acts on " +
                     std::to_string(policy.action_dim()) + "; this env has " +
                     std::to_string(env->observation_space().size()) + " and " + std::to_string(env->action_space().size()));
  // The policy clips to the box it was exported with: another box would send actions this env never allows.
  const Box& box = env->action_space();
  for (int j = 0; j < policy.action_dim(); ++j)
    if (policy.action_low()[size_t(j)] != float(box.low[size_t(j)]) || policy.action_high()[size_t(j)] != float(box.high[size_t(j)]))
      throw InputError(policy_file + ": action " + std::to_string(j) + " is clipped to [" +
                       std::to_string(policy.action_low()[size_t(j)]) + ", " + std::to_string(policy.action_high()[size_t(j)]) +
                       "] by the policy, the env's box is [" + std::to_string(box.low[size_t(j)]) + ", " +
                       std::to_string(box.high[size_t(j)]) + "]");
  std::vector<double> obs, action(size_t(policy.action_dim()));
  Info info;
  Transition t;
  env->reset(o.seed, obs, info);
  policy.reset();
  std::vector<double> act_us, prepare_us, period_us;
  act_us.reserve(size_t(o.steps));
  prepare_us.reserve(size_t(o.steps));
  period_us.reserve(size_t(o.steps));
  const int64_t period_ns = int64_t(1e9 / o.rate_hz);
  int64_t misses = 0, episodes = 0;
  double returns = 0, episode_return = 0;
  const int64_t start = now_ns();
  int64_t deadline = start, previous = start;
  for (int64_t k = 0; k < o.steps; ++k) {
    const int64_t t0 = now_ns();
    policy.act(obs.data(), action.data());
    const int64_t t1 = now_ns();
    env->step(action, t);
    episode_return += t.reward;
    obs = t.obs;
    if (t.terminated || t.truncated) {
      returns += episode_return, episode_return = 0, ++episodes;
      env->reset(std::nullopt, obs, info);
      policy.reset();
    }
    const int64_t t2 = now_ns();
    policy.prepare();  // the next action's share that needs no observation, in this period's slack
    prepare_us.push_back(double(now_ns() - t2) * 1e-3);
    act_us.push_back(double(t1 - t0) * 1e-3);
    if (k > 0) period_us.push_back(double(t0 - previous) * 1e-3);
    previous = t0;
    deadline += period_ns;
    if (now_ns() > deadline) {
      ++misses;  // late: the next period starts now, its deadline stays on the grid
    } else {
      timespec ts{time_t(deadline / 1'000'000'000), long(deadline % 1'000'000'000)};
      while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {
      }
    }
  }
  const double wall = double(now_ns() - start) * 1e-9;
  return {{"steps", o.steps},
          {"episodes", episodes},
          {"return_mean", episodes > 0 ? nlohmann::json(returns / double(episodes)) : nlohmann::json(nullptr)},
          {"rate_hz", o.rate_hz},
          {"achieved_rate_hz", double(o.steps) / wall},
          {"deadline_misses", misses},
          {"act_p50_us", percentile(act_us, 0.5)},
          {"act_p99_us", percentile(act_us, 0.99)},
          {"prepare_p50_us", percentile(prepare_us, 0.5)},
          {"prepare_p99_us", percentile(prepare_us, 0.99)},
          {"period_p50_us", percentile(period_us, 0.5)},
          {"period_p99_us", percentile(period_us, 0.99)}};
}

}  // namespace sapps
