// The per-env mirror (optics/mirror_state.hpp): stroke clamping, the first-order lag's step
// response, refused commands that leave the state alone, and a flat mirror at once.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/error.hpp"
#include "optics/mirror_state.hpp"

namespace sapps {
namespace {

TEST(MirrorState, StrokeClamping) {
  MirrorState m(12, 0.0, 5e-6);
  std::vector<double> cmd(12, 1e-6);
  EXPECT_FALSE(m.command(cmd.data(), 1e-4));
  EXPECT_FALSE(m.clamped());
  EXPECT_EQ(m.positions()[3], 1e-6);
  cmd[3] = 6e-6;
  cmd[7] = -9e-6;
  EXPECT_TRUE(m.command(cmd.data(), 1e-4));
  EXPECT_TRUE(m.clamped());
  EXPECT_EQ(m.positions()[3], 5e-6);
  EXPECT_EQ(m.positions()[7], -5e-6);
  EXPECT_EQ(m.positions()[0], 1e-6);
  cmd[3] = 5e-6;  // exactly at the limit is not clamping
  cmd[7] = 0;
  EXPECT_FALSE(m.command(cmd.data(), 1e-4));
  cmd[5] = NAN;
  EXPECT_THROW(m.command(cmd.data(), 1e-4), InputError);
  EXPECT_EQ(m.positions()[3], 5e-6);  // a refused command leaves the state alone
  m.flatten();
  for (double p : m.positions()) EXPECT_EQ(p, 0.0);
}

TEST(MirrorState, WithoutAStrokeAModalMirrorTakesTheCommandAsItIs) {
  MirrorState m(10, 0.0);
  std::vector<double> cmd{0, 1, -2, 3e-3, 1e300, -1e300, 0.5, 7, 8, 9};
  EXPECT_FALSE(m.command(cmd.data(), 1e-4));
  EXPECT_EQ(m.positions(), cmd);
  EXPECT_FALSE(m.command(cmd.data(), 0.0));  // no lag: dt = 0 is fine
}

TEST(MirrorState, LagStepResponseIsFirstOrder) {
  const double tau = 1e-3, dt = 1e-4;
  MirrorState m(20, tau, 5e-6);
  std::vector<double> cmd(20, 2e-6);
  // s_k = 1 - (1-α)^k with 1 - α = exp(-dt/τ), i.e. 1 - exp(-t/τ) at t = k dt.
  for (int k = 1; k <= 30; ++k) {
    m.command(cmd.data(), dt);
    EXPECT_NEAR(m.positions()[10], 2e-6 * (1 - std::exp(-k * dt / tau)), 1e-18) << "step " << k;
  }
  EXPECT_THROW(m.command(cmd.data(), 0.0), InputError);  // a lag needs dt > 0
  m.flatten();  // flat at once, lag or not
  EXPECT_EQ(m.positions()[10], 0.0);
  EXPECT_THROW(MirrorState(3, -1.0), InputError);
  EXPECT_THROW(MirrorState(3, 0.0, 0.0), InputError);
}

}  // namespace
}  // namespace sapps
