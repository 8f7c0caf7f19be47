// The classical baselines rank as physics says they must on the same static screens.
#include <gtest/gtest.h>

#include "control/baseline.hpp"
#include "control/oracle_controller.hpp"
#include "core/rng.hpp"
#include "envs/ao/ao_config_io.hpp"
#include "envs/ao/ao_env.hpp"

namespace sapps {
namespace {

// The oracle minimises the residual phase, which is not exactly the coupling optimum: on the mean it
// matches or beats the 10-iteration Shack-Hartmann loop (which reaches ~77 % of its correction).
TEST(Controllers, ClassicalBaselinesRankAsExpected) {
  const AoConfig c = load_ao_config("thesis", {"atmosphere.mode=quasi_static", "atmosphere.r0=0.25", "sim.precision=float32"},
                                    SAPPS_CONFIG_DIR);
  const AoSystem system(c);
  const int screens = 24;
  const auto flat = run_baseline(system, "flat", screens, 5, 0);
  const auto sh = run_baseline(system, "shack-hartmann", screens, 5, 10);
  const auto spgd = run_baseline(system, "spgd", screens, 5, 200);
  const auto oracle = run_baseline(system, "oracle", screens, 5, 0);
  int sh_wins = 0, spgd_wins = 0;
  for (int s = 0; s < screens; ++s) {
    sh_wins += sh.couplings[s] > flat.couplings[s];
    spgd_wins += spgd.couplings[s] > flat.couplings[s];
  }
  EXPECT_GT(oracle.coupling.mean, sh.coupling.mean - 0.02);
  EXPECT_GT(oracle.coupling.mean, flat.coupling.mean + 0.1);
  EXPECT_GT(sh.coupling.mean, flat.coupling.mean + 0.1);
  EXPECT_GT(spgd.coupling.mean, flat.coupling.mean + 0.05);
  EXPECT_GE(sh_wins, screens - 2);
  EXPECT_GE(spgd_wins, screens - 4);
}

TEST(Controllers, BaselineIsReproducible) {
  const AoConfig c = load_ao_config("thesis", {"atmosphere.mode=quasi_static", "sim.precision=float32"}, SAPPS_CONFIG_DIR);
  const AoSystem system(c);
  EXPECT_EQ(run_baseline(system, "shack-hartmann", 3, 9, 10).couplings, run_baseline(system, "shack-hartmann", 3, 9, 10).couplings);
  EXPECT_NE(run_baseline(system, "flat", 3, 9, 0).couplings, run_baseline(system, "flat", 3, 10, 0).couplings);
}

// AoSystem::action_from_actuators undoes actuators_from_action for every mapping (the reference's
// surface-std normalisation whatever the piston, a linear stroke, a zonal mirror).
TEST(ActionSpace, ActionFromActuatorsInvertsTheActionMapping) {
  for (const std::vector<std::string>& sets :
       {std::vector<std::string>{}, {"dm.normalisation=stroke", "dm.stroke=1e-6"}, {"dm.type=zonal", "dm.actuators_across=6", "sim.pupil_pixels=64"}}) {
    const AoSystem system(load_ao_config("thesis", sets, SAPPS_CONFIG_DIR));
    Rng rng(4, 0);
    std::vector<double> a(size_t(system.action_dim())), act(size_t(system.num_actuators())), back(a.size());
    for (int trial = 0; trial < 20; ++trial) {
      for (double& v : a) v = rng.uniform(-1, 1);
      system.actuators_from_action(a.data(), act.data());
      if (system.modal_dm()) act[0] *= 1.7;  // a piston the mapping would not give: no measure sees it
      system.action_from_actuators(act.data(), back.data());
      for (size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(back[i], a[i], 1e-9) << sets.size() << " " << trial << " " << i;
    }
  }
}

// Through a linear stroke the oracle's mirror is reachable by an action; through the reference's
// surface-std normalisation it is not (its surface std is fixed), and it couples less.
TEST(ActionSpace, TheOracleThroughTheActionSpace) {
  const std::vector<std::string> quasi{"atmosphere.mode=quasi_static", "sim.precision=float32"};
  std::vector<std::string> stroke = quasi;
  stroke.insert(stroke.end(), {"dm.normalisation=stroke", "dm.stroke=1e-6"});
  const AoSystem linear(load_ao_config("thesis", stroke, SAPPS_CONFIG_DIR));
  const auto via_action = run_baseline(linear, "oracle-action", 6, 3, 0), direct = run_baseline(linear, "oracle", 6, 3, 0);
  for (size_t s = 0; s < direct.couplings.size(); ++s)
    EXPECT_NEAR(via_action.couplings[s], direct.couplings[s], 1e-5 * direct.couplings[s]) << s;  // float32 arithmetic
  const AoSystem reference(load_ao_config("thesis", quasi, SAPPS_CONFIG_DIR));
  EXPECT_LT(run_baseline(reference, "oracle-action", 12, 3, 0).coupling.mean, run_baseline(reference, "oracle", 12, 3, 0).coupling.mean - 0.02);
  // The teacher's label is the action of the env's current screen; stepping with it is the oracle-action step.
  auto env = AoEnv::create(std::make_shared<const AoSystem>(load_ao_config("thesis", stroke, SAPPS_CONFIG_DIR)), 0, 2);
  std::vector<double> obs;
  Info info;
  env->reset(2, obs, info);
  OracleController teacher(env->system(), true);
  const std::vector<double> label = teacher.action_for(*env);
  Transition by_action, by_mirror;
  env->step(label, by_action);
  std::vector<double> mirror(size_t(env->system().num_actuators()));
  env->system().actuators_from_action(label.data(), mirror.data());
  for (size_t i = 1; i < mirror.size(); ++i) EXPECT_NEAR(env->actuators()[i], mirror[i], 1e-18);
}

}  // namespace
}  // namespace sapps
