// Observation and action spaces of the six tasks (M§2, §3).
#include <limits>

#include "tests/envs/mujoco_test_util.hpp"

namespace sapps {
namespace {
using namespace mujoco_test;

struct Dims {
  std::string task;
  int obs, obs_with_x, act;
};

TEST(MujocoSpaces, DimensionsAndBoundsPerTask) {
  const std::vector<Dims> dims = {{"halfcheetah", 17, 18, 6}, {"walker2d", 17, 18, 6}, {"hopper", 11, 12, 3},
                                  {"ant", 27, 29, 8},         {"swimmer", 8, 10, 2},   {"reacher", 11, 11, 2}};
  const double inf = std::numeric_limits<double>::infinity();
  for (const Dims& d : dims) {
    SCOPED_TRACE(d.task);
    MujocoConfig c = mujoco_defaults(d.task);
    auto env = make_env(c);
    const Box& o = env->observation_space();
    EXPECT_EQ(o.shape, std::vector<int>{d.obs});
    EXPECT_EQ(o.dtype, "float64");
    for (int i = 0; i < o.size(); ++i) {
      EXPECT_EQ(o.low[i], -inf);
      EXPECT_EQ(o.high[i], inf);
    }
    const Box& a = env->action_space();
    EXPECT_EQ(a.shape, std::vector<int>{d.act});
    EXPECT_EQ(a.dtype, "float32");
    EXPECT_EQ(a.low, std::vector<double>(d.act, -1.0));
    EXPECT_EQ(a.high, std::vector<double>(d.act, 1.0));

    std::vector<double> obs;
    Info info;
    env->reset(3, obs, info);
    EXPECT_EQ(int(obs.size()), d.obs);
    EXPECT_TRUE(info.items().empty());  // reset info is {} in every v4 task
    Transition t;
    env->step(std::vector<double>(d.act, 0.2), t);
    EXPECT_EQ(int(t.obs.size()), d.obs);

    if (d.task != "reacher") {  // Reacher-v4 takes no options
      c.exclude_current_positions_from_observation = false;
      EXPECT_EQ(make_env(c)->observation_space().size(), d.obs_with_x);
    }
  }
}

TEST(MujocoSpaces, AntWithContactForcesHasAllFourteenBodies) {
  MujocoConfig c = mujoco_defaults("ant");
  c.use_contact_forces = true;
  EXPECT_EQ(make_env(c)->observation_space().size(), 111);
  c.exclude_current_positions_from_observation = false;
  EXPECT_EQ(make_env(c)->observation_space().size(), 113);
}

// The observation is the documented slice of qpos/qvel (M§3 tables).
TEST(MujocoSpaces, ObservationLayout) {
  for (const std::string& task : kTasks) {
    SCOPED_TRACE(task);
    auto env = make_env(task);
    std::vector<double> obs;
    Info info;
    env->reset(5, obs, info);
    Transition t;
    for (int s = 0; s < 30; ++s) env->step(scripted_action(s, env->action_space().size()), t);
    const auto q = qpos(*env), v = qvel(*env);
    std::vector<double> expected;
    if (task == "halfcheetah" || task == "walker2d" || task == "hopper") {
      expected.assign(q.begin() + 1, q.end());
      for (double x : v) expected.push_back(task == "halfcheetah" ? x : std::clamp(x, -10.0, 10.0));
    } else if (task == "ant" || task == "swimmer") {
      expected.assign(q.begin() + 2, q.end());
      expected.insert(expected.end(), v.begin(), v.end());
    } else {  // reacher
      const mjData* d = env->data();
      const int tip = mj_name2id(env->model(), mjOBJ_BODY, "fingertip");
      const int target = mj_name2id(env->model(), mjOBJ_BODY, "target");
      expected = {std::cos(q[0]), std::cos(q[1]), std::sin(q[0]), std::sin(q[1]), q[2], q[3], v[0], v[1]};
      for (int k = 0; k < 3; ++k) expected.push_back(d->xpos[3 * tip + k] - d->xpos[3 * target + k]);
      EXPECT_EQ(expected[10], 0.0);  // both bodies stay at z = 0.01
    }
    EXPECT_EQ(t.obs, expected);
  }
}

}  // namespace
}  // namespace sapps
