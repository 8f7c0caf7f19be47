// Reward terms recomputed from the state before and after each step of a scripted rollout, with the
// reference's constants written out here (M§2 dt, §3 weights), compared with reward and info.
#include <numeric>

#include "tests/envs/mujoco_test_util.hpp"

namespace sapps {
namespace {
using namespace mujoco_test;

double sum_sq(const std::vector<double>& a) {
  return std::inner_product(a.begin(), a.end(), a.begin(), 0.0);
}
std::vector<double> body_xpos(const MujocoEnv& env, const char* name) {
  const int id = mj_name2id(env.model(), mjOBJ_BODY, name);
  return {env.data()->xpos + 3 * id, env.data()->xpos + 3 * id + 3};
}

constexpr double kTol = 1e-12;  // the same arithmetic in another order

struct Rollout {
  std::unique_ptr<MujocoEnv> env;
  Transition t;
  explicit Rollout(const MujocoConfig& c) : env(make_env(c)) {
    std::vector<double> obs;
    Info info;
    env->reset(11, obs, info);
  }
};

// HalfCheetah, Walker2d, Hopper, Swimmer: the forward term is rootx (or slider1) progress over dt.
TEST(MujocoReward, QposForwardTasks) {
  struct Case {
    std::string task;
    double dt, ctrl_weight, healthy;
  };
  for (const Case& k : {Case{"halfcheetah", 0.05, 0.1, 0}, Case{"walker2d", 0.008, 1e-3, 1},
                        Case{"hopper", 0.008, 1e-3, 1}, Case{"swimmer", 0.04, 1e-4, 0}}) {
    SCOPED_TRACE(k.task);
    Rollout r(mujoco_defaults(k.task));
    EXPECT_NEAR(r.env->dt(), k.dt, 1e-15);
    for (int s = 0; s < 40; ++s) {
      const auto a = scripted_action(s, r.env->action_space().size());
      const auto before = qpos(*r.env);
      r.env->step(a, r.t);
      const auto after = qpos(*r.env);
      const double vx = (after[0] - before[0]) / k.dt, ctrl = k.ctrl_weight * sum_sq(a);
      EXPECT_NEAR(r.t.reward, vx + k.healthy - ctrl, kTol);
      EXPECT_EQ(r.t.info.get("x_position"), after[0]);
      EXPECT_NEAR(r.t.info.get("x_velocity"), vx, kTol);
      if (k.task == "halfcheetah") {
        EXPECT_NEAR(r.t.info.get("reward_run"), vx, kTol);
        EXPECT_NEAR(r.t.info.get("reward_ctrl"), -ctrl, kTol);
        EXPECT_EQ(r.t.info.items().size(), 4u);
      } else if (k.task == "swimmer") {
        const double vy = (after[1] - before[1]) / k.dt;
        EXPECT_NEAR(r.t.info.get("reward_fwd"), vx, kTol);
        EXPECT_NEAR(r.t.info.get("forward_reward"), vx, kTol);
        EXPECT_NEAR(r.t.info.get("reward_ctrl"), -ctrl, kTol);
        EXPECT_EQ(r.t.info.get("y_position"), after[1]);
        EXPECT_NEAR(r.t.info.get("y_velocity"), vy, kTol);
        EXPECT_NEAR(r.t.info.get("distance_from_origin"), std::hypot(after[0], after[1]), kTol);
        EXPECT_EQ(r.t.info.items().size(), 8u);
      } else {
        EXPECT_EQ(r.t.info.items().size(), 2u);
      }
    }
  }
}

// A larger forward weight scales only the forward term.
TEST(MujocoReward, ForwardWeightOption) {
  MujocoConfig c = mujoco_defaults("halfcheetah");
  c.forward_reward_weight = 2.5;
  Rollout r(c);
  const auto a = scripted_action(0, 6);
  const double x = qpos(*r.env)[0];
  r.env->step(a, r.t);
  EXPECT_NEAR(r.t.reward, 2.5 * (qpos(*r.env)[0] - x) / 0.05 - 0.1 * sum_sq(a), kTol);
}

// Ant: the torso's xpos (not qpos), read right after stepping.
TEST(MujocoReward, AntUsesTorsoXpos) {
  Rollout r(mujoco_defaults("ant"));
  for (int s = 0; s < 40; ++s) {
    const auto a = scripted_action(s, 8);
    const auto before = body_xpos(*r.env, "torso");
    r.env->step(a, r.t);
    const auto after = body_xpos(*r.env, "torso");
    const double vx = (after[0] - before[0]) / 0.05, vy = (after[1] - before[1]) / 0.05, ctrl = 0.5 * sum_sq(a);
    EXPECT_NEAR(r.t.reward, vx + 1.0 - ctrl, kTol);
    EXPECT_NEAR(r.t.info.get("reward_forward"), vx, kTol);
    EXPECT_NEAR(r.t.info.get("forward_reward"), vx, kTol);
    EXPECT_NEAR(r.t.info.get("reward_ctrl"), -ctrl, kTol);
    EXPECT_EQ(r.t.info.get("reward_survive"), 1.0);
    EXPECT_EQ(r.t.info.get("x_position"), after[0]);
    EXPECT_EQ(r.t.info.get("y_position"), after[1]);
    EXPECT_NEAR(r.t.info.get("x_velocity"), vx, kTol);
    EXPECT_NEAR(r.t.info.get("y_velocity"), vy, kTol);
    EXPECT_NEAR(r.t.info.get("distance_from_origin"), std::hypot(after[0], after[1]), kTol);
    EXPECT_EQ(r.t.info.items().size(), 9u);
  }
  // xpos lags qpos after mj_step (RK4: the last stage), so the env must not have re-run kinematics.
  EXPECT_NE(r.env->data()->xpos[3 * 1], r.env->data()->qpos[0]);
}

// Ant with contact forces: clip(cfrc_ext) of all 14 bodies in the observation, its cost in the
// reward, and v4's overwritten reward_ctrl.
TEST(MujocoReward, AntContactForces) {
  MujocoConfig c = mujoco_defaults("ant");
  c.use_contact_forces = true;
  Rollout r(c);
  std::vector<double> obs;
  Info info;
  r.env->reset(11, obs, info);
  for (int i = 27; i < 111; ++i) EXPECT_EQ(obs[i], 0.0) << i;  // mj_forward does not fill cfrc_ext
  bool touched = false;
  for (int s = 0; s < 20; ++s) {
    const auto a = scripted_action(s, 8);
    const auto before = body_xpos(*r.env, "torso");
    r.env->step(a, r.t);
    const mjData* d = r.env->data();
    double contact = 0;
    for (int i = 0; i < 84; ++i) {
      const double f = std::clamp(d->cfrc_ext[i], -1.0, 1.0);
      EXPECT_EQ(r.t.obs[27 + i], f);
      contact += f * f;
      touched |= f != 0;
    }
    for (int i = 0; i < 6; ++i) EXPECT_EQ(r.t.obs[27 + i], 0.0);  // the world row
    contact *= 5e-4;
    const double vx = (d->xpos[3] - before[0]) / 0.05;
    EXPECT_NEAR(r.t.reward, vx + 1.0 - 0.5 * sum_sq(a) - contact, kTol);
    EXPECT_NEAR(r.t.info.get("reward_ctrl"), -contact, kTol);
  }
  EXPECT_TRUE(touched);
}

// cfrc_ext rows are torque (3) then force (3): at rest the four feet carry the weight in entry 5.
TEST(MujocoReward, AntContactForceLayout) {
  MujocoConfig c = mujoco_defaults("ant");
  c.use_contact_forces = true;
  Rollout r(c);
  for (int s = 0; s < 100; ++s) r.env->step(std::vector<double>(8, 0.0), r.t);
  const mjModel* m = r.env->model();
  double total_mass = 0, feet_normal = 0;
  for (int b = 0; b < m->nbody; ++b) total_mass += m->body_mass[b];
  for (int b : {4, 7, 10, 13}) {  // the ankle bodies
    feet_normal += r.env->data()->cfrc_ext[6 * b + 5];
    EXPECT_EQ(r.t.obs[27 + 6 * b + 5], 1.0) << b;  // clipped to contact_force_max
  }
  EXPECT_NEAR(feet_normal, total_mass * 9.81, 0.05 * total_mass * 9.81);
}

// Reacher: the reward belongs to the state before the step; the previous observation holds the
// fingertip-target vector.
TEST(MujocoReward, ReacherRewardBeforeSimulating) {
  Rollout r(mujoco_defaults("reacher"));
  std::vector<double> obs;
  Info info;
  r.env->reset(11, obs, info);
  for (int s = 0; s < 50; ++s) {
    const auto a = scripted_action(s, 2);
    const double dist = std::sqrt(obs[8] * obs[8] + obs[9] * obs[9] + obs[10] * obs[10]);
    r.env->step(a, r.t);
    EXPECT_NEAR(r.t.info.get("reward_dist"), -dist, kTol);
    EXPECT_NEAR(r.t.info.get("reward_ctrl"), -sum_sq(a), kTol);
    EXPECT_NEAR(r.t.reward, -dist - sum_sq(a), kTol);
    EXPECT_EQ(r.t.info.items().size(), 2u);
    obs = r.t.obs;
  }
}

// The env passes the raw action: MuJoCo clamps ctrl, so an out-of-range action moves the model as
// the clipped one does, while the control cost is charged on the raw value.
TEST(MujocoReward, RawActionInCostClampedInDynamics) {
  for (const std::string& task : kTasks) {
    SCOPED_TRACE(task);
    Rollout raw(mujoco_defaults(task)), clipped(mujoco_defaults(task));
    const int n = raw.env->action_space().size();
    for (int s = 0; s < 10; ++s) {
      const auto a = scripted_action(s, n, 3.0);
      std::vector<double> c(a);
      for (double& x : c) x = std::clamp(x, -1.0, 1.0);
      raw.env->step(a, raw.t);
      clipped.env->step(c, clipped.t);
      EXPECT_EQ(raw.t.obs, clipped.t.obs);
      const double weight = mujoco_defaults(task).ctrl_cost_weight;
      EXPECT_NEAR(clipped.t.reward - raw.t.reward, weight * (sum_sq(a) - sum_sq(c)), 1e-9);
    }
  }
}

}  // namespace
}  // namespace sapps
