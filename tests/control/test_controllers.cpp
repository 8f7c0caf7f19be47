// The classical baselines rank as physics says they must on the same static screens.
#include <gtest/gtest.h>

#include "control/baseline.hpp"
#include "envs/ao/ao_config_io.hpp"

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

}  // namespace
}  // namespace sapps
