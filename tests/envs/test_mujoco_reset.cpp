// reset(seed): determinism, per-env streams, the noise of each task (M§1.3, §3).
#include "tests/envs/mujoco_test_util.hpp"

namespace sapps {
namespace {
using namespace mujoco_test;

std::vector<double> rollout(MujocoEnv& env, std::optional<uint64_t> seed, int steps) {
  std::vector<double> obs, trace;
  Info info;
  env.reset(seed, obs, info);
  trace = obs;
  Transition t;
  for (int s = 0; s < steps; ++s) {
    env.step(scripted_action(s, env.action_space().size()), t);
    trace.insert(trace.end(), t.obs.begin(), t.obs.end());
    trace.push_back(t.reward);
  }
  return trace;
}

TEST(MujocoReset, SameSeedSameRolloutOtherSeedOther) {
  for (const std::string& task : kTasks) {
    SCOPED_TRACE(task);
    auto a = make_env(task), b = make_env(task);
    const auto first = rollout(*a, 42, 30);
    EXPECT_EQ(first, rollout(*b, 42, 30));  // a fresh env
    EXPECT_EQ(first, rollout(*a, 42, 30));  // the same env after an episode: mj_resetData clears it
    EXPECT_NE(first, rollout(*a, 43, 30));
    EXPECT_NE(rollout(*a, 42, 0), rollout(*a, std::nullopt, 0));  // an unseeded reset continues the stream
  }
}

TEST(MujocoReset, EnvIndexSelectsTheStream) {
  const MujocoConfig c = mujoco_defaults("hopper");
  auto model = MujocoModel::load(mujoco_model_path(c), "hopper");
  auto e0 = MujocoEnv::create(model, c, 0, 9), e1 = MujocoEnv::create(model, c, 1, 9);
  EXPECT_NE(rollout(*e0, std::nullopt, 0), rollout(*e1, std::nullopt, 0));
  EXPECT_EQ(rollout(*e1, 9, 0), rollout(*MujocoEnv::create(model, c, 1, 0), 9, 0));
}

// The noise lies in the documented ranges around qpos0 (and zero velocity).
TEST(MujocoReset, NoiseRanges) {
  for (const std::string& task : kTasks) {
    SCOPED_TRACE(task);
    auto env = make_env(task);
    const mjModel* m = env->model();
    const double s = task == "walker2d" || task == "hopper" ? 5e-3 : 0.1;
    double max_dq = 0, max_v = 0;
    for (uint64_t seed = 0; seed < 50; ++seed) {
      std::vector<double> obs;
      Info info;
      env->reset(seed, obs, info);
      const auto q = qpos(*env), v = qvel(*env);
      const int ntrans = task == "ant" ? 3 : (task == "reacher" ? 2 : m->nq);  // Ant's quaternion: below
      for (int i = 0; i < ntrans; ++i) {
        EXPECT_LE(std::abs(q[i] - m->qpos0[i]), s);
        max_dq = std::max(max_dq, std::abs(q[i] - m->qpos0[i]));
      }
      for (int i = 0; i < m->nv; ++i) max_v = std::max(max_v, std::abs(v[i]));
      if (task == "walker2d" || task == "hopper" || task == "swimmer") {
        EXPECT_LE(max_v, s);
      }
      if (task == "ant") {
        // Noise on all four components, then mj_forward normalises the quaternion in place.
        const double norm = std::sqrt(q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6]);
        EXPECT_NEAR(norm, 1.0, 1e-14);
        EXPECT_NE(q[4], 0.0);
        for (int i = 7; i < 15; ++i) EXPECT_LE(std::abs(q[i] - m->qpos0[i]), s);
      }
      if (task == "reacher") {
        EXPECT_LT(std::hypot(q[2], q[3]), 0.2);  // the goal, drawn in the disc
        EXPECT_EQ(v[2], 0.0);
        EXPECT_EQ(v[3], 0.0);
        EXPECT_LE(std::max(std::abs(v[0]), std::abs(v[1])), 0.005);
      }
      EXPECT_EQ(env->data()->time, 0.0);
      EXPECT_EQ(env->episode_step(), 0);
    }
    EXPECT_GT(max_dq, s / 2);  // the noise is there, at its scale
    if (task == "halfcheetah" || task == "ant") {
      EXPECT_GT(max_v, s);  // 0.1·N(0,1): beyond 0.1 often
    }
  }
}

}  // namespace
}  // namespace sapps
