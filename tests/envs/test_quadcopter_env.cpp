// The hover task of R§7: analytic heights for scripted actions, noise statistics, reward,
// bounds, episode ends, the realistic mode's delay, latency and lag, and determinism.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "envs/quadcopter/quadcopter_env.hpp"

using namespace sapps;

namespace {

QuadcopterConfig noiseless() {
  QuadcopterConfig c;
  c.noise.process_spread = 0;
  c.task.initial_height_spread = 0;
  return c;
}

std::string error_of(QuadcopterEnv& env, const std::vector<double>& action) {
  Transition t;
  try {
    env.step(action, t);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(QuadcopterEnv, SpacesAreTheThesisOnes) {
  QuadcopterEnv env(QuadcopterConfig{});
  EXPECT_EQ(env.observation_space().shape, std::vector<int>{2});
  EXPECT_EQ(env.action_space().shape, std::vector<int>{1});
  EXPECT_DOUBLE_EQ(env.action_space().low[0], -0.2);
  EXPECT_DOUBLE_EQ(env.action_space().high[0], 0.2);
  EXPECT_DOUBLE_EQ(env.observation_space().low[1], -0.2);
}

TEST(QuadcopterEnv, ScriptedActionsGiveTheEulerHeights) {
  QuadcopterEnv env(noiseless());
  std::vector<double> obs;
  Info info;
  env.reset(1, obs, info);
  ASSERT_EQ(obs, (std::vector<double>{0.1, 0.0}));
  // 0.5 is clipped to 0.2; -1 to -0.2; the floor at -0.01 stops the descent.
  const std::vector<double> actions = {0.1, 0.5, -0.05, 0.0, -1, -1, -1, -1, -1, -1, -1, -1};
  double z = 0.1;
  Transition t;
  for (double a : actions) {
    const double u = std::clamp(a, -0.2, 0.2);
    z = std::max(z + u * 0.1, -0.01);
    env.step({a}, t);
    EXPECT_NEAR(t.obs[0], z, 1e-15);
    EXPECT_DOUBLE_EQ(t.obs[1], u);
    EXPECT_NEAR(t.reward, -std::fabs(z - 1.0), 1e-15);
    EXPECT_NEAR(t.info.get("height"), z, 1e-15);
    EXPECT_NEAR(t.info.get("height_error"), z - 1.0, 1e-15);
    EXPECT_DOUBLE_EQ(t.info.get("command"), u);
    EXPECT_FALSE(t.terminated);
    EXPECT_FALSE(t.truncated);
  }
  EXPECT_DOUBLE_EQ(t.obs[0], -0.01);  // on the floor
}

TEST(QuadcopterEnv, ProcessNoiseIsAUniformRandomWalkOfOneCentimetre) {
  QuadcopterConfig c;
  c.task.floor_height = -1e9;  // keep the clamp out of the statistics
  QuadcopterEnv env(c);
  std::vector<double> obs;
  Info info;
  Transition t;
  double sum = 0, sum2 = 0, lo = 1, hi = -1;
  int n = 0;
  for (int ep = 0; ep < 50; ++ep) {
    env.reset(std::nullopt, obs, info);
    EXPECT_GE(obs[0], 0.09);
    EXPECT_LT(obs[0], 0.11);
    double z = obs[0];
    for (int k = 0; k < 100; ++k) {
      env.step({0.2}, t);
      const double d = t.obs[0] - (z + 0.02);  // the noise of this step
      z = t.obs[0];
      sum += d, sum2 += d * d, ++n;
      lo = std::min(lo, d), hi = std::max(hi, d);
    }
  }
  const double mean = sum / n, var = sum2 / n - mean * mean;
  EXPECT_NEAR(mean, 0.0, 4 * 0.0058 / std::sqrt(n));
  EXPECT_NEAR(var, 0.02 * 0.02 / 12, 0.1 * 0.02 * 0.02 / 12);  // U(-a, a): a²/3
  EXPECT_GE(lo, -0.01 - 1e-12);
  EXPECT_LE(hi, 0.01 + 1e-12);
  EXPECT_LT(lo, -0.0099);  // the whole range is used
  EXPECT_GT(hi, 0.0099);
}

TEST(QuadcopterEnv, SensorNoiseIsGaussianAndOnlyInTheObservation) {
  QuadcopterConfig c = noiseless();
  c.noise.sensor_sigma = 0.01;
  QuadcopterEnv env(c);
  std::vector<double> obs;
  Info info;
  Transition t;
  double sum = 0, sum2 = 0, sum4 = 0;
  int n = 0;
  env.reset(3, obs, info);
  for (int ep = 0; ep < 50; ++ep) {
    for (int k = 0; k < 100; ++k) {
      env.step({0.05}, t);
      EXPECT_DOUBLE_EQ(t.obs[0], t.info.get("measured_height"));
      const double e = t.obs[0] - t.info.get("height");
      sum += e, sum2 += e * e, sum4 += e * e * e * e, ++n;
    }
    EXPECT_TRUE(t.truncated);
    env.reset(std::nullopt, obs, info);
  }
  const double mean = sum / n, var = sum2 / n;
  EXPECT_NEAR(mean, 0.0, 4 * 0.01 / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(var), 0.01, 0.01 * 0.04);
  EXPECT_NEAR(sum4 / n / (var * var), 3.0, 0.3);  // Gaussian kurtosis, not uniform's 1.8
  // The reward is the true altitude's error, not the measured one's.
  EXPECT_NEAR(t.reward, -std::fabs(t.info.get("height") - 1.0), 1e-15);
}

TEST(QuadcopterEnv, TruncatedAfterExactlyOneHundredSteps) {
  QuadcopterEnv env(QuadcopterConfig{});
  std::vector<double> obs;
  Info info;
  env.reset(0, obs, info);
  Transition t;
  for (int k = 1; k <= 100; ++k) {
    env.step({0.1}, t);
    EXPECT_EQ(t.truncated, k == 100) << "step " << k;
    EXPECT_FALSE(t.terminated);
  }
  EXPECT_EQ(env.episode_step(), 100);
}

TEST(QuadcopterEnv, TerminatedAtTheCeiling) {
  QuadcopterConfig c = noiseless();
  c.task.initial_height = 2.45;  // ceiling at 2.5 m
  QuadcopterEnv env(c);
  std::vector<double> obs;
  Info info;
  env.reset(0, obs, info);
  Transition t;
  env.step({0.2}, t);  // 2.47
  EXPECT_FALSE(t.terminated);
  env.step({0.2}, t);  // 2.49
  EXPECT_FALSE(t.terminated);
  env.step({0.2}, t);  // 2.51
  EXPECT_TRUE(t.terminated);
  EXPECT_FALSE(t.truncated);
}

TEST(QuadcopterEnv, BadActionsNameTheIndex) {
  QuadcopterEnv env(QuadcopterConfig{});
  std::vector<double> obs;
  Info info;
  env.reset(0, obs, info);
  EXPECT_NE(error_of(env, {std::nan("")}).find("action[0]"), std::string::npos);
  EXPECT_NE(error_of(env, {std::numeric_limits<double>::infinity()}).find("action[0]"), std::string::npos);
  EXPECT_NE(error_of(env, {0.1, 0.1}).find("2 values, expected 1"), std::string::npos);
  EXPECT_EQ(error_of(env, {5.0}), "");  // clipped by default

  QuadcopterConfig c;
  c.action.out_of_range = "error";
  QuadcopterEnv strict(c);
  strict.reset(0, obs, info);
  const std::string e = error_of(strict, {0.3});
  EXPECT_NE(e.find("action[0] = 0.3 is outside"), std::string::npos) << e;
  EXPECT_EQ(error_of(strict, {0.2}), "");
}

TEST(QuadcopterEnv, BadConfigNamesTheKey) {
  QuadcopterConfig c;
  c.realistic.radio_latency = 0.1;
  try {
    QuadcopterEnv env(c);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "quadcopter.radio_latency");
  }
  c = QuadcopterConfig{};
  c.action.out_of_range = "wrap";
  EXPECT_THROW(QuadcopterEnv env(c), ConfigError);
}

TEST(QuadcopterEnv, SameSeedSameTrajectory) {
  QuadcopterConfig c;
  c.realistic.enabled = true;  // uses both streams
  auto run = [&](std::optional<uint64_t> seed, int index) {
    QuadcopterEnv env(c, index);
    std::vector<double> obs, all;
    Info info;
    Transition t;
    for (int ep = 0; ep < 3; ++ep) {
      env.reset(ep == 0 ? seed : std::nullopt, obs, info);
      all.insert(all.end(), obs.begin(), obs.end());
      for (int k = 0; k < 100; ++k) {
        env.step({0.2 * std::sin(0.1 * k)}, t);
        all.insert(all.end(), t.obs.begin(), t.obs.end());
      }
    }
    return all;
  };
  EXPECT_EQ(run(7, 0), run(7, 0));
  EXPECT_NE(run(7, 0), run(8, 0));
  EXPECT_NE(run(7, 0), run(7, 1));
  EXPECT_EQ(run(std::nullopt, 0), run(10, 0));  // the default seed is sim.seed = 10
}

TEST(QuadcopterEnv, RealisticDelayHoldsTheCommandBackWholePeriods) {
  QuadcopterConfig c = noiseless();
  c.realistic.enabled = true;
  c.realistic.velocity_time_constant = 0;
  c.realistic.radio_latency = 0;
  c.realistic.sensor_sigma = 0;
  c.realistic.delay_steps = 2;
  QuadcopterEnv env(c);
  std::vector<double> obs;
  Info info;
  env.reset(0, obs, info);
  Transition t;
  const std::vector<double> actions = {0.2, -0.1, 0.0, 0.0, 0.0};
  const std::vector<double> heights = {0.1, 0.1, 0.12, 0.11, 0.11};  // u_n acts during step n + 2
  for (size_t k = 0; k < actions.size(); ++k) {
    env.step({actions[k]}, t);
    EXPECT_NEAR(t.info.get("height"), heights[k], 1e-12) << "step " << k;
    EXPECT_DOUBLE_EQ(t.obs[1], actions[k]);  // the observation shows the command sent
  }
}

TEST(QuadcopterEnv, RealisticRadioLatencyDelaysWithinThePeriod) {
  QuadcopterConfig c = noiseless();
  c.realistic.enabled = true;
  c.realistic.velocity_time_constant = 0;
  c.realistic.sensor_sigma = 0;
  c.realistic.radio_latency = 0.004;
  QuadcopterEnv env(c);
  std::vector<double> obs;
  Info info;
  env.reset(0, obs, info);
  Transition t;
  env.step({0.2}, t);  // the old command (0) for 4 ms, then 0.2 for 96 ms
  EXPECT_NEAR(t.info.get("height"), 0.1 + 0.2 * 0.096, 1e-12);
  env.step({-0.2}, t);  // 0.2 for 4 ms, then -0.2 for 96 ms
  EXPECT_NEAR(t.info.get("height"), 0.1 + 0.2 * 0.096 + 0.2 * 0.004 - 0.2 * 0.096, 1e-12);
}

TEST(QuadcopterEnv, RealisticVelocityFollowsAFirstOrderLag) {
  QuadcopterConfig c = noiseless();
  c.realistic.enabled = true;
  c.realistic.velocity_time_constant = 0.3;
  c.realistic.radio_latency = 0;
  c.realistic.sensor_sigma = 0;
  QuadcopterEnv env(c);
  std::vector<double> obs;
  Info info;
  env.reset(0, obs, info);
  Transition t;
  const double u = 0.15, tau = 0.3;
  for (int n = 1; n <= 20; ++n) {
    env.step({u}, t);
    const double time = 0.1 * n;
    EXPECT_NEAR(t.info.get("velocity"), u * (1 - std::exp(-time / tau)), 1e-12);
    EXPECT_NEAR(t.info.get("height"), 0.1 + u * (time - tau * (1 - std::exp(-time / tau))), 1e-12);
  }
}

TEST(QuadcopterEnv, RealisticModeOffIsTheThesisBitForBit) {
  // All realistic effects at zero give exactly the thesis arithmetic, noise included.
  QuadcopterConfig a, b;
  b.realistic.enabled = true;
  b.realistic.velocity_time_constant = 0;
  b.realistic.radio_latency = 0;
  b.realistic.sensor_sigma = 0;
  QuadcopterEnv ea(a), eb(b);
  std::vector<double> oa, ob;
  Info info;
  ea.reset(5, oa, info);
  eb.reset(5, ob, info);
  Transition ta, tb;
  for (int k = 0; k < 100; ++k) {
    const double act = 0.3 * std::cos(0.2 * k);
    ea.step({act}, ta);
    eb.step({act}, tb);
    ASSERT_EQ(ta.obs, tb.obs) << "step " << k;
  }
}
