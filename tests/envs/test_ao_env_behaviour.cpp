// Determinism, episode logic, bad input and the vector env.
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.hpp"
#include "envs/ao/ao_config_io.hpp"
#include "envs/ao/ao_env.hpp"
#include "envs/ao/frame_stack.hpp"
#include "envs/vector_env.hpp"

namespace sapps {
namespace {

std::shared_ptr<const AoSystem> make_system(const std::vector<std::string>& sets) {
  return std::make_shared<const AoSystem>(load_ao_config("thesis", sets, SAPPS_CONFIG_DIR));
}

std::vector<double> fixed_action(int step, int dim) {
  std::vector<double> a(dim);
  for (int i = 0; i < dim; ++i) a[i] = std::sin(0.7 * step + 1.3 * i);
  return a;
}

std::vector<double> trajectory(AoEnv& env, int steps) {
  std::vector<double> out, obs;
  Info info;
  env.reset(7, obs, info);
  Transition t;
  for (int s = 0; s < steps; ++s) {
    env.step(fixed_action(s, 9), t);
    out.insert(out.end(), t.obs.begin(), t.obs.end());
    out.push_back(t.reward);
    out.push_back(t.info.get("coupling"));
  }
  return out;
}

TEST(AoEnv, SameSeedSameTrajectory) {
  auto system = make_system({"sim.precision=float32", "atmosphere.velocity=500"});
  auto a = AoEnv::create(system, 3, 11), b = AoEnv::create(system, 3, 11);
  EXPECT_EQ(trajectory(*a, 30), trajectory(*b, 30));
}

TEST(AoEnv, EnvsOfOneSeedAreDistinct) {
  auto system = make_system({"sim.precision=float32"});
  auto a = AoEnv::create(system, 0, 11), b = AoEnv::create(system, 1, 11);
  EXPECT_NE(trajectory(*a, 3), trajectory(*b, 3));
}

TEST(AoEnv, EpisodeTruncatesAfterConfiguredSteps) {
  auto system = make_system({"sim.precision=float32", "episode.steps=5"});
  auto env = AoEnv::create(system, 0, 1);
  std::vector<double> obs;
  Info info;
  env->reset(1, obs, info);
  Transition t;
  for (int s = 0; s < 5; ++s) {
    env->step(fixed_action(s, 9), t);
    EXPECT_FALSE(t.terminated);
    EXPECT_EQ(t.truncated, s == 4) << s;
  }
}

TEST(AoEnv, DynamicResetKeepsTimeAndMirror) {
  // The reference's dynamic runs: reset neither advances time nor flattens the mirror, so the
  // reset observation equals the last step's (A§7.2).
  auto system = make_system({"sim.precision=float64"});
  auto env = AoEnv::create(system, 0, 1);
  std::vector<double> obs;
  Info info;
  env->reset(1, obs, info);
  Transition t;
  for (int s = 0; s < 3; ++s) env->step(fixed_action(s, 9), t);
  env->reset(std::nullopt, obs, info);
  EXPECT_EQ(obs, t.obs);
}

TEST(AoEnv, SemiDynamicDrawsANewScreenEachEpisode) {
  auto system = make_system({"atmosphere.mode=semi_dynamic", "sim.precision=float32"});
  auto env = AoEnv::create(system, 0, 1);
  std::vector<double> obs1, obs2, s1, s2;
  Info info;
  env->reset(1, obs1, info);
  env->screen_phase(s1);
  env->reset(std::nullopt, obs2, info);
  env->screen_phase(s2);
  EXPECT_NE(s1, s2);
  auto quasi = AoEnv::create(make_system({"atmosphere.mode=quasi_static", "sim.precision=float32"}), 0, 1);
  quasi->reset(1, obs1, info);
  quasi->screen_phase(s1);
  quasi->reset(std::nullopt, obs2, info);
  quasi->screen_phase(s2);
  EXPECT_EQ(s1, s2);
}

TEST(AoEnv, RejectsNonFiniteAndWrongSizedActions) {
  auto env = AoEnv::create(make_system({"sim.precision=float32"}), 0, 1);
  std::vector<double> obs;
  Info info;
  env->reset(1, obs, info);
  Transition t;
  std::vector<double> a(9, 0.1);
  a[4] = NAN;
  try {
    env->step(a, t);
    FAIL() << "NaN accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("action[4]"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("nan"), std::string::npos) << e.what();
  }
  a[4] = INFINITY;
  EXPECT_THROW(env->step(a, t), InputError);
  EXPECT_THROW(env->step(std::vector<double>(8, 0.0), t), InputError);
  // Nothing moved: the next valid step is the first step of the episode.
  const double time_before = env->time();
  env->step(std::vector<double>(9, 0.0), t);
  EXPECT_DOUBLE_EQ(env->time(), time_before + 1e-4);
}

TEST(AoEnv, OutOfRangeActionsClippedLikeTheReferenceAgent) {
  auto system = make_system({"sim.precision=float64", "atmosphere.enabled=false"});
  auto env = AoEnv::create(system, 0, 1);
  std::vector<double> obs;
  Info info;
  Transition big, clipped;
  env->reset(1, obs, info);
  env->step(std::vector<double>(9, 7.0), big);
  env->step(std::vector<double>(9, 1.0), clipped);
  EXPECT_EQ(big.obs, clipped.obs);
  auto strict = AoEnv::create(make_system({"atmosphere.enabled=false", "action.out_of_range=error"}), 0, 1);
  strict->reset(1, obs, info);
  EXPECT_THROW(strict->step(std::vector<double>(9, 7.0), big), InputError);
}

TEST(VectorEnv, ResultsIndependentOfThreadCount) {
  auto system = make_system({"sim.precision=float32", "episode.steps=4"});
  auto run = [&](int threads) {
    std::vector<std::unique_ptr<Env>> envs;
    for (int i = 0; i < 5; ++i) envs.push_back(AoEnv::create(system, i, 42));
    VectorEnv venv(std::move(envs), threads);
    std::vector<double> obs, all;
    std::vector<Info> infos;
    venv.reset(42, obs, infos);
    VectorStep out;
    for (int s = 0; s < 9; ++s) {
      std::vector<double> actions;
      for (int i = 0; i < 5; ++i) {
        auto a = fixed_action(s + 3 * i, 9);
        actions.insert(actions.end(), a.begin(), a.end());
      }
      venv.step(actions, out);
      all.insert(all.end(), out.obs.begin(), out.obs.end());
      all.insert(all.end(), out.rewards.begin(), out.rewards.end());
      for (int i = 0; i < 5; ++i) all.push_back(out.truncated[i]);
    }
    return all;
  };
  EXPECT_EQ(run(1), run(2));
}

TEST(VectorEnv, BadActionRowLeavesEveryEnvUntouched) {
  auto system = make_system({"sim.precision=float32"});
  std::vector<std::unique_ptr<Env>> envs;
  for (int i = 0; i < 3; ++i) envs.push_back(AoEnv::create(system, i, 1));
  VectorEnv venv(std::move(envs), 2);
  std::vector<double> obs;
  std::vector<Info> infos;
  venv.reset(1, obs, infos);
  std::vector<double> actions(27, 0.0);
  actions[9 + 2] = NAN;
  VectorStep out;
  try {
    venv.step(actions, out);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("env 1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("action[2]"), std::string::npos) << e.what();
  }
  for (int i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(static_cast<AoEnv&>(venv.env(i)).time(), 0.0);
}

TEST(FrameStack, StacksObservationsAndActionsOldestFirst) {
  auto system = make_system({"sim.precision=float32"});
  FrameStack env(AoEnv::create(system, 0, 1), 3);
  ASSERT_EQ(env.observation_space().size(), 3 * (25 + 9));
  std::vector<double> obs;
  Info info;
  env.reset(1, obs, info);
  for (int i = 0; i < 2 * 25; ++i) EXPECT_EQ(obs[i], 0.0);     // rows without history are zeros
  for (int i = 75; i < 75 + 27; ++i) EXPECT_EQ(obs[i], 0.0);   // reset records a zero action
  const std::vector<double> reset_row(obs.begin() + 50, obs.begin() + 75);
  Transition t1, t2;
  std::vector<double> a1(9, 0.5), a2(9, -2.0);
  env.step(a1, t1);
  env.step(a2, t2);
  // Rows: [reset obs, obs after a1, obs after a2]; actions [0, a1, clip(a2)].
  EXPECT_EQ(std::vector<double>(t2.obs.begin(), t2.obs.begin() + 25), reset_row);
  EXPECT_EQ(std::vector<double>(t2.obs.begin() + 25, t2.obs.begin() + 50), std::vector<double>(t1.obs.begin() + 50, t1.obs.begin() + 75));
  for (int i = 0; i < 9; ++i) {
    EXPECT_EQ(t2.obs[75 + i], 0.0);
    EXPECT_EQ(t2.obs[84 + i], 0.5);
    EXPECT_EQ(t2.obs[93 + i], -1.0);
  }
}

}  // namespace
}  // namespace sapps

namespace sapps {
namespace {

TEST(AoEnvMirrors, DiskHarmonicAndZonalMirrorsDriveTheEnv) {
  for (const std::vector<std::string>& sets :
       {std::vector<std::string>{"dm.basis=disk_harmonic", "sim.pupil_pixels=64"},
        std::vector<std::string>{"dm.type=zonal", "dm.actuators_across=6", "sim.pupil_pixels=64"}}) {
    auto system = make_system(sets);
    auto env = AoEnv::create(system, 0, 1);
    std::vector<double> obs;
    Info info;
    env->reset(1, obs, info);
    Transition flat, pushed;
    env->measure_now(nullptr, flat);
    std::vector<double> a(env->action_space().size(), 0.0);
    a[0] = 0.8;
    env->step(a, pushed);
    EXPECT_TRUE(std::isfinite(pushed.reward));
    EXPECT_NE(pushed.info.get("coupling"), flat.info.get("coupling")) << sets[0];
  }
}

TEST(AoEnvMirrors, ZonalActuatorLagIsFirstOrder) {
  auto system = make_system({"dm.type=zonal", "dm.actuators_across=6", "sim.pupil_pixels=64",
                             "dm.lag_time_constant=2e-4", "atmosphere.enabled=false"});
  auto env = AoEnv::create(system, 0, 1);
  std::vector<double> obs;
  Info info;
  env->reset(1, obs, info);
  std::vector<double> a(env->action_space().size(), 0.0);
  a[3] = 1.0;  // one actuator to full command
  Transition t;
  const double target = system->config().dm.actuator_stroke, k = 1 - std::exp(-1e-4 / 2e-4);
  for (int s = 1; s <= 4; ++s) {
    env->step(a, t);
    EXPECT_NEAR(env->actuators()[3], target * (1 - std::pow(1 - k, s)), 1e-12 * target) << s;
  }
}

// The same lag on the modal mirror (one mirror interface: optics/mirror_state.hpp), and a seeded
// reset flattens it at once.
TEST(AoEnvMirrors, ModalMirrorLagIsFirstOrder) {
  auto system = make_system({"dm.lag_time_constant=3e-4", "atmosphere.enabled=false"});
  auto lagless = make_system({"atmosphere.enabled=false"});
  auto env = AoEnv::create(system, 0, 1), direct = AoEnv::create(lagless, 0, 1);
  std::vector<double> obs;
  Info info;
  env->reset(1, obs, info);
  direct->reset(1, obs, info);
  std::vector<double> a(env->action_space().size(), 0.0);
  a[2] = 0.7;
  Transition t, u;
  const double k = 1 - std::exp(-1e-4 / 3e-4);
  direct->step(a, u);
  const double target = direct->actuators()[3];  // mode 3 = action 2 behind the fixed piston
  ASSERT_NE(target, 0.0);
  for (int s = 1; s <= 4; ++s) {
    env->step(a, t);
    EXPECT_NEAR(env->actuators()[3], target * (1 - std::pow(1 - k, s)), 1e-12 * std::fabs(target)) << s;
  }
  EXPECT_NE(t.info.get("coupling"), u.info.get("coupling"));  // the lagging mirror is not there yet
  env->reset(2, obs, info);
  EXPECT_EQ(env->actuators()[3], 0.0);
}

}  // namespace
}  // namespace sapps

namespace sapps {
namespace {

TEST(AoEnvRewards, StrehlAndSsimTermsWhenWeighted) {
  auto system = make_system({"atmosphere.enabled=false", "reward.strehl_weight=1", "reward.ssim_weight=1"});
  auto env = AoEnv::create(system, 0, 1);
  std::vector<double> obs;
  Info info;
  env->reset(1, obs, info);
  Transition flat, tilted;
  env->step(std::vector<double>(9, 0.0), flat);  // zero action: piston only, a perfect beam
  EXPECT_NEAR(flat.info.get("strehl"), 1.0, 1e-12);
  EXPECT_NEAR(flat.info.get("ssim"), 1.0, 1e-12);
  std::vector<double> a(9, 0.0);
  a[3] = 1.0;  // astigmatism
  env->step(a, tilted);
  EXPECT_LT(tilted.info.get("strehl"), 0.9);
  EXPECT_LT(tilted.info.get("ssim"), 0.99);
  // reward = coupling/0.757 − 0.05·tilt + ssim + strehl
  const double expected = tilted.info.get("coupling") / 0.757 - 0.05 * tilted.info.get("tilt_error") +
                          tilted.info.get("ssim") + tilted.info.get("strehl");
  EXPECT_NEAR(tilted.reward, expected, 1e-12);
}

TEST(AoEnvRewards, ThresholdReplacesLowRewards) {
  auto env = AoEnv::create(make_system({"atmosphere.enabled=false", "reward.threshold_enabled=true", "reward.threshold=1.1"}), 0, 1);
  std::vector<double> obs;
  Info info;
  env->reset(1, obs, info);
  Transition good, bad;
  env->step(std::vector<double>(9, 0.0), good);  // 1.1497 > 1.1
  EXPECT_GT(good.reward, 1.1);
  env->step(std::vector<double>(9, 1.0), bad);
  EXPECT_EQ(bad.reward, -1.0);
}

// atmosphere.screens = shared: every env of a seed sees the same screen (one turbulence profile for
// all, the thesis's quasi-static text read literally); per_env (the default): each its own.
TEST(AoEnv, SharedScreensAreOneProfileForEveryEnv) {
  for (const char* screens : {"shared", "per_env"}) {
    SCOPED_TRACE(screens);
    auto system = make_system({"atmosphere.mode=quasi_static", std::string("atmosphere.screens=") + screens,
                               "episode.flat_mirror_at_reset=true"});
    auto a = AoEnv::create(system, 0, 11), b = AoEnv::create(system, 7, 11), c = AoEnv::create(system, 7, 12);
    std::vector<double> oa, ob, oc;
    Info info;
    a->reset(11, oa, info), b->reset(11, ob, info), c->reset(12, oc, info);
    if (std::string(screens) == "shared") {
      EXPECT_EQ(oa, ob);
    } else {
      EXPECT_NE(oa, ob);
    }
    EXPECT_NE(ob, oc);  // another seed, another screen
  }
}

}  // namespace
}  // namespace sapps

