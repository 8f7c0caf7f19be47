// Health rules (strict bounds for Walker2d and Hopper, inclusive for Ant), the v4 healthy-reward
// quirk, and truncation at max_episode_steps (M§1.2, §3.2-3.4).
#include <limits>

#include "tests/envs/mujoco_test_util.hpp"

namespace sapps {
namespace {
using namespace mujoco_test;

// An env at its reset state, with qpos[i] = value (mj_forward after).
struct Posed {
  std::unique_ptr<MujocoEnv> env;
  explicit Posed(const MujocoConfig& c) : env(make_env(c)) {
    std::vector<double> obs;
    Info info;
    env->reset(1, obs, info);
  }
  bool healthy_with(int i, double value, bool velocity = false) {
    auto q = qpos(*env), v = qvel(*env);
    (velocity ? v : q)[i] = value;
    env->set_state(q, v);
    return env->healthy();
  }
};

TEST(MujocoTermination, Walker2dStrictBounds) {
  Posed p(mujoco_defaults("walker2d"));
  EXPECT_TRUE(p.healthy_with(1, 1.25));
  EXPECT_FALSE(p.healthy_with(1, 0.8));
  EXPECT_TRUE(p.healthy_with(1, std::nextafter(0.8, 1.0)));
  EXPECT_FALSE(p.healthy_with(1, 2.0));
  EXPECT_TRUE(p.healthy_with(1, std::nextafter(2.0, 0.0)));
  p.healthy_with(1, 1.25);
  EXPECT_FALSE(p.healthy_with(2, 1.0));
  EXPECT_FALSE(p.healthy_with(2, -1.0));
  EXPECT_TRUE(p.healthy_with(2, 0.999));
  EXPECT_TRUE(p.healthy_with(2, -0.999));
}

TEST(MujocoTermination, HopperStrictBounds) {
  Posed p(mujoco_defaults("hopper"));
  EXPECT_TRUE(p.healthy_with(1, 1.25));
  EXPECT_FALSE(p.healthy_with(1, 0.7));
  EXPECT_TRUE(p.healthy_with(1, std::nextafter(0.7, 1.0)));
  EXPECT_TRUE(p.healthy_with(1, 1e6));  // no upper bound on the height
  p.healthy_with(1, 1.25);
  EXPECT_FALSE(p.healthy_with(2, 0.2));
  EXPECT_FALSE(p.healthy_with(2, -0.2));
  EXPECT_TRUE(p.healthy_with(2, 0.199));
  p.healthy_with(2, 0.0);
  // qpos[2:] and every qvel entry (unclipped) in (-100, 100); qpos[0:2] are not checked.
  EXPECT_TRUE(p.healthy_with(0, 500.0));
  EXPECT_FALSE(p.healthy_with(3, 100.0));
  EXPECT_TRUE(p.healthy_with(3, 99.0));
  p.healthy_with(3, 0.0);
  EXPECT_FALSE(p.healthy_with(0, 100.0, true));
  EXPECT_FALSE(p.healthy_with(0, -100.0, true));
  EXPECT_TRUE(p.healthy_with(0, 99.9, true));
  EXPECT_FALSE(p.healthy_with(5, 150.0, true));
}

TEST(MujocoTermination, AntInclusiveBoundsAndFiniteness) {
  Posed p(mujoco_defaults("ant"));
  EXPECT_TRUE(p.healthy_with(2, 0.75));
  EXPECT_TRUE(p.healthy_with(2, 0.2));
  EXPECT_TRUE(p.healthy_with(2, 1.0));
  EXPECT_FALSE(p.healthy_with(2, std::nextafter(0.2, 0.0)));
  EXPECT_FALSE(p.healthy_with(2, std::nextafter(1.0, 2.0)));
  p.healthy_with(2, 0.75);
  // mj_forward rejects (resets) non-finite states, so write it directly.
  p.env->mutable_data()->qvel[4] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(p.env->healthy());
  p.env->mutable_data()->qvel[4] = 0;
  p.env->mutable_data()->qpos[9] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(p.env->healthy());
}

TEST(MujocoTermination, NonTerminatingTasks) {
  for (const std::string task : {"halfcheetah", "swimmer", "reacher"}) {
    SCOPED_TRACE(task);
    Posed p(mujoco_defaults(task));
    Transition t;
    for (int s = 0; s < 50; ++s) {
      p.env->step(scripted_action(s, p.env->action_space().size(), 1.0), t);
      EXPECT_FALSE(t.terminated);
    }
  }
}

// A fallen walker (torso at 0.5 m): terminated, and v4 still pays the healthy term on that step.
TEST(MujocoTermination, HealthyRewardQuirk) {
  for (bool terminate : {true, false}) {
    for (const std::string task : {"walker2d", "hopper"}) {
      SCOPED_TRACE(task + (terminate ? " terminate" : " no terminate"));
      MujocoConfig c = mujoco_defaults(task);
      c.terminate_when_unhealthy = terminate;
      Posed p(c);
      auto q = qpos(*p.env);
      q[1] = 0.5;
      p.env->set_state(q, qvel(*p.env));
      const std::vector<double> a(p.env->action_space().size(), 0.0);
      Transition t;
      p.env->step(a, t);
      ASSERT_FALSE(p.env->healthy());
      const double vx = t.info.get("x_velocity");
      EXPECT_EQ(t.terminated, terminate);
      EXPECT_NEAR(t.reward, vx + (terminate ? 1.0 : 0.0), 1e-12);
    }
  }
  for (bool terminate : {true, false}) {
    MujocoConfig c = mujoco_defaults("ant");
    c.terminate_when_unhealthy = terminate;
    Posed p(c);
    auto q = qpos(*p.env);
    q[2] = 1.5;  // above healthy_z_max; it stays above for one 0.05 s step
    p.env->set_state(q, qvel(*p.env));
    Transition t;
    p.env->step(std::vector<double>(8, 0.0), t);
    ASSERT_FALSE(p.env->healthy());
    EXPECT_EQ(t.terminated, terminate);
    EXPECT_EQ(t.info.get("reward_survive"), terminate ? 1.0 : 0.0);
  }
}

TEST(MujocoTermination, TruncatedOnTheLastStep) {
  for (const std::string& task : kTasks) {
    SCOPED_TRACE(task);
    MujocoConfig c = mujoco_defaults(task);
    c.max_episode_steps = task == "reacher" ? 50 : 7;
    EXPECT_EQ(mujoco_defaults(task).max_episode_steps, task == "reacher" ? 50 : 1000);
    c.terminate_when_unhealthy = false;  // count steps only
    auto env = make_env(c);
    std::vector<double> obs;
    Info info;
    Transition t;
    for (int episode = 0; episode < 2; ++episode) {
      env->reset(std::nullopt, obs, info);
      for (int s = 1; s <= c.max_episode_steps; ++s) {
        env->step(std::vector<double>(env->action_space().size(), 0.1), t);
        EXPECT_EQ(t.truncated, s == c.max_episode_steps) << s;
      }
    }
  }
}

TEST(MujocoTermination, DefaultEpisodeIsAThousandSteps) {
  auto env = make_env("halfcheetah");
  std::vector<double> obs;
  Info info;
  env->reset(0, obs, info);
  Transition t;
  for (int s = 1; s <= 1000; ++s) {
    env->step(scripted_action(s, 6), t);
    ASSERT_EQ(t.truncated, s == 1000) << s;
  }
}

// Both flags on the same step.
TEST(MujocoTermination, TerminatedAndTruncatedTogether) {
  MujocoConfig c = mujoco_defaults("walker2d");
  c.max_episode_steps = 1;
  Posed p(c);
  auto q = qpos(*p.env);
  q[1] = 0.5;
  p.env->set_state(q, qvel(*p.env));
  Transition t;
  p.env->step(std::vector<double>(6, 0.0), t);
  EXPECT_TRUE(t.terminated);
  EXPECT_TRUE(t.truncated);
}

}  // namespace
}  // namespace sapps
