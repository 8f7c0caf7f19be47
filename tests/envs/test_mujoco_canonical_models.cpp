// The shipped models (models/mujoco, authored from M§5) against the canonical Gymnasium files in
// ../shared/mujoco-models: the same compiled model and the same rollout. Skipped without them.
#include <map>

#include "core/rng.hpp"
#include "tests/envs/mujoco_test_util.hpp"

namespace sapps {
namespace {
using namespace mujoco_test;

class MujocoCanonical : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    dir_ = shared_models_dir();
    if (dir_.empty()) GTEST_SKIP() << "no canonical models at " << SAPPS_SHARED_MODELS << " (clone without ../shared)";
    shipped_config_ = canonical_config_ = mujoco_defaults(GetParam());
    canonical_config_.model_dir = dir_;
    shipped_ = MujocoModel::load(mujoco_model_path(shipped_config_), GetParam());
    canonical_ = MujocoModel::load(mujoco_model_path(canonical_config_), GetParam());
  }
  std::string dir_;
  MujocoConfig shipped_config_, canonical_config_;
  std::shared_ptr<const MujocoModel> shipped_, canonical_;
};

// Element-wise to 1e-12 relative: the authored text may differ from the canonical in the last
// digits of a float (0.2 vs 0.19999999999999996), nothing more.
void expect_close(const char* what, const mjtNum* a, const mjtNum* b, int n) {
  for (int i = 0; i < n; ++i)
    EXPECT_NEAR(a[i], b[i], 1e-12 * std::max(1.0, std::abs(b[i]))) << what << "[" << i << "]";
}
template <class T>
void expect_equal(const char* what, const T* a, const T* b, int n) {
  for (int i = 0; i < n; ++i) EXPECT_EQ(a[i], b[i]) << what << "[" << i << "]";
}

TEST_P(MujocoCanonical, SameCompiledModel) {
  const mjModel* s = shipped_->get();
  const mjModel* c = canonical_->get();
  ASSERT_EQ(s->nq, c->nq);
  ASSERT_EQ(s->nv, c->nv);
  ASSERT_EQ(s->nu, c->nu);
  ASSERT_EQ(s->nbody, c->nbody);
  ASSERT_EQ(s->njnt, c->njnt);
  ASSERT_EQ(s->ngeom, c->ngeom);
  EXPECT_EQ(s->opt.timestep, c->opt.timestep);
  EXPECT_EQ(s->opt.integrator, c->opt.integrator);
  expect_close("gravity", s->opt.gravity, c->opt.gravity, 3);
  EXPECT_EQ(s->opt.density, c->opt.density);
  EXPECT_EQ(s->opt.viscosity, c->opt.viscosity);
  EXPECT_EQ(s->nstack, c->nstack);
  expect_close("body_mass", s->body_mass, c->body_mass, s->nbody);
  expect_close("body_inertia", s->body_inertia, c->body_inertia, 3 * s->nbody);
  expect_close("body_pos", s->body_pos, c->body_pos, 3 * s->nbody);
  expect_close("body_ipos", s->body_ipos, c->body_ipos, 3 * s->nbody);
  expect_equal("body_parentid", s->body_parentid, c->body_parentid, s->nbody);
  expect_equal("jnt_type", s->jnt_type, c->jnt_type, s->njnt);
  expect_equal("jnt_limited", s->jnt_limited, c->jnt_limited, s->njnt);
  expect_close("jnt_range", s->jnt_range, c->jnt_range, 2 * s->njnt);
  expect_close("jnt_axis", s->jnt_axis, c->jnt_axis, 3 * s->njnt);
  expect_close("jnt_pos", s->jnt_pos, c->jnt_pos, 3 * s->njnt);
  expect_close("jnt_stiffness", s->jnt_stiffness, c->jnt_stiffness, s->njnt);
  expect_close("jnt_margin", s->jnt_margin, c->jnt_margin, s->njnt);
  expect_close("jnt_solref", s->jnt_solref, c->jnt_solref, mjNREF * s->njnt);
  expect_close("jnt_solimp", s->jnt_solimp, c->jnt_solimp, mjNIMP * s->njnt);
  expect_close("qpos0", s->qpos0, c->qpos0, s->nq);
  expect_close("qpos_spring", s->qpos_spring, c->qpos_spring, s->nq);
  expect_close("dof_damping", s->dof_damping, c->dof_damping, s->nv);
  expect_close("dof_armature", s->dof_armature, c->dof_armature, s->nv);
  expect_equal("geom_type", s->geom_type, c->geom_type, s->ngeom);
  expect_equal("geom_bodyid", s->geom_bodyid, c->geom_bodyid, s->ngeom);
  expect_equal("geom_contype", s->geom_contype, c->geom_contype, s->ngeom);
  expect_equal("geom_conaffinity", s->geom_conaffinity, c->geom_conaffinity, s->ngeom);
  expect_equal("geom_condim", s->geom_condim, c->geom_condim, s->ngeom);
  expect_close("geom_size", s->geom_size, c->geom_size, 3 * s->ngeom);
  expect_close("geom_pos", s->geom_pos, c->geom_pos, 3 * s->ngeom);
  expect_close("geom_quat", s->geom_quat, c->geom_quat, 4 * s->ngeom);
  expect_close("geom_friction", s->geom_friction, c->geom_friction, 3 * s->ngeom);
  expect_close("geom_margin", s->geom_margin, c->geom_margin, s->ngeom);
  expect_close("geom_solref", s->geom_solref, c->geom_solref, mjNREF * s->ngeom);
  expect_close("geom_solimp", s->geom_solimp, c->geom_solimp, mjNIMP * s->ngeom);
  expect_equal("actuator_trnid", s->actuator_trnid, c->actuator_trnid, 2 * s->nu);
  expect_equal("actuator_ctrllimited", s->actuator_ctrllimited, c->actuator_ctrllimited, s->nu);
  expect_close("actuator_gear", s->actuator_gear, c->actuator_gear, 6 * s->nu);
  expect_close("actuator_ctrlrange", s->actuator_ctrlrange, c->actuator_ctrlrange, 2 * s->nu);
}

// The compiled masses listed in M§5 (given there to 4-5 significant digits).
TEST_P(MujocoCanonical, MassesOfTheSpec) {
  const std::map<std::string, std::vector<std::pair<const char*, double>>> masses = {
      {"halfcheetah", {{"torso", 6.2502}, {"bthigh", 1.5435}, {"bshin", 1.5874}, {"bfoot", 1.0954},
                       {"fthigh", 1.4381}, {"fshin", 1.2008}, {"ffoot", 0.8845}}},
      {"walker2d", {{"torso", 3.6652}, {"thigh", 4.0579}, {"leg", 2.7814}, {"foot", 3.1667},
                    {"thigh_left", 4.0579}, {"leg_left", 2.7814}, {"foot_left", 3.1667}}},
      {"hopper", {{"torso", 3.6652}, {"thigh", 4.0579}, {"leg", 2.7814}, {"foot", 5.3156}}},
      {"ant", {{"torso", 0.32725}, {"front_left_leg", 0.039158}, {"aux_1", 0.039158}, {"aux_4", 0.039158}}},
      {"swimmer", {{"torso", 35.6047}, {"mid", 35.6047}, {"back", 35.6047}}},
      {"reacher", {{"body0", 0.035605}, {"body1", 0.035605}, {"fingertip", 0.0041888}, {"target", 0.0030536}}}};
  const mjModel* m = shipped_->get();
  for (const auto& [body, mass] : masses.at(GetParam()))
    EXPECT_NEAR(m->body_mass[mj_name2id(m, mjOBJ_BODY, body)], mass, 1e-4 * mass) << body;
  if (GetParam() == "ant") {
    EXPECT_NEAR(m->body_mass[4], 0.067592, 1e-4 * 0.067592);  // an ankle body
  }
}

// The same seeded reset and 100 steps of a fixed action sequence. Four tasks compile to the same
// bits and roll out bit for bit. Walker2d's and Hopper's canonical files carry lengths like
// 0.19999999999999996 (from a global-to-local conversion) where M§5, and so the shipped file,
// says 0.2: 4e-17 at reset, measured 7e-14 after 100 steps (contacts amplify it), so 1e-9 is
// round-off with margin; a real model difference moves the state by far more within 100 steps.
TEST_P(MujocoCanonical, SameRollout) {
  const bool bit_identical = GetParam() != "walker2d" && GetParam() != "hopper";
  const double tol = bit_identical ? 0.0 : 1e-9;
  auto shipped = MujocoEnv::create(shipped_, shipped_config_);
  auto canonical = MujocoEnv::create(canonical_, canonical_config_);
  std::vector<double> obs_s, obs_c;
  Info info;
  shipped->reset(5, obs_s, info);
  canonical->reset(5, obs_c, info);
  for (size_t i = 0; i < obs_c.size(); ++i) EXPECT_NEAR(obs_s[i], obs_c[i], tol) << i;
  Rng rng(8);
  Transition ts, tc;
  for (int s = 0; s < 100; ++s) {
    std::vector<double> a(shipped->action_space().size());
    for (double& x : a) x = rng.uniform(-1, 1);
    shipped->step(a, ts);
    canonical->step(a, tc);
    for (int i = 0; i < shipped->model()->nq; ++i)
      ASSERT_NEAR(shipped->data()->qpos[i], canonical->data()->qpos[i], tol) << "step " << s << " qpos " << i;
    for (int i = 0; i < shipped->model()->nv; ++i)
      ASSERT_NEAR(shipped->data()->qvel[i], canonical->data()->qvel[i], tol) << "step " << s << " qvel " << i;
    if (bit_identical) {
      ASSERT_EQ(ts.obs, tc.obs) << "step " << s;
    }
    ASSERT_NEAR(ts.reward, tc.reward, tol) << "step " << s;
    ASSERT_EQ(ts.terminated, tc.terminated) << "step " << s;
  }
}

INSTANTIATE_TEST_SUITE_P(Tasks, MujocoCanonical, ::testing::ValuesIn(kTasks),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace sapps
