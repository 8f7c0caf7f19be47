#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/error.hpp"
#include "optics/grid.hpp"
#include "optics/zonal_dm.hpp"

namespace sapps {
namespace {

// A grid on which actuators fall on pixel centres: 45 pixels of size δ, D = 44 δ, so the rim
// actuators sit on the outer pixel centres and pitch = 44 δ / 11 = 4 δ for 12 actuators across.
struct AlignedSetup {
  Grid grid = Grid::symmetric(45, 45.0);  // δ = 1
  double diameter = 44.0;
};

TEST(ZonalDm, ActuatorCountAndPitch) {
  AlignedSetup s;
  ZonalDmModel dm(s.grid, s.diameter);
  EXPECT_DOUBLE_EQ(dm.pitch(), 4.0);
  // In pitch units the lattice is u = ±0.5 .. ±5.5 and the keep radius is 5.5 + 0.5 = 6.
  // Per quadrant (u, v) with u² + v² <= 36: u = 0.5 and 1.5 keep 6 values of v, 2.5 and 3.5
  // keep 5, 4.5 keeps 4, 5.5 keeps 2: 28 per quadrant, 112 in all.
  EXPECT_EQ(dm.num_actuators(), 112);
  EXPECT_EQ(dm.influence().rows(), s.grid.size());
  EXPECT_EQ(dm.influence().cols(), 112);
}

TEST(ZonalDm, OnePokeIsGaussianWithCouplingAtNeighbour) {
  AlignedSetup s;
  ZonalDmModel dm(s.grid, s.diameter);
  // Find the actuator at (-2 pitch... ) nearest the centre: x = y = -2 (pixel 20 both ways).
  int poked = -1;
  for (int a = 0; a < dm.num_actuators(); ++a)
    if (dm.actuator_x()[a] == -2.0 && dm.actuator_y()[a] == -2.0) poked = a;
  ASSERT_GE(poked, 0);
  std::vector<double> cmd(dm.num_actuators(), 0.0), surf(s.grid.size());
  cmd[poked] = 1e-6;
  dm.surface(cmd.data(), surf.data());
  const int n = s.grid.n;
  auto at = [&](int ix, int iy) { return surf[iy * n + ix]; };
  ASSERT_DOUBLE_EQ(s.grid.coord(20), -2.0);
  EXPECT_NEAR(at(20, 20), 1e-6, 1e-18);                 // on the actuator
  EXPECT_NEAR(at(24, 20), 0.15e-6, 1e-18);              // nearest neighbour, r = pitch
  EXPECT_NEAR(at(20, 16), 0.15e-6, 1e-18);
  EXPECT_NEAR(at(24, 24), 0.15 * 0.15 * 1e-6, 1e-18);   // diagonal, r² = 2 pitch²
  EXPECT_NEAR(at(22, 20), std::pow(0.15, 0.25) * 1e-6, 1e-18);  // half pitch: c^(1/4)
  EXPECT_NEAR(dm.influence_at(4.0), 0.15, 1e-15);
}

TEST(ZonalDm, ApertureOnlySupportMatchesFullGrid) {
  AlignedSetup s;
  ZonalDmParams p;
  ZonalDmModel full(s.grid, s.diameter, p);
  p.aperture_only = true;
  ZonalDmModel ap(s.grid, s.diameter, p);
  EXPECT_LT(ap.influence().rows(), full.influence().rows());
  std::vector<double> cmd(full.num_actuators());
  for (int a = 0; a < full.num_actuators(); ++a) cmd[a] = 1e-7 * std::sin(0.37 * a);
  std::vector<double> sf(s.grid.size()), sa(s.grid.size(), 123.0);
  full.surface(cmd.data(), sf.data());
  ap.surface(cmd.data(), sa.data());
  const double r2 = 0.25 * s.diameter * s.diameter;
  for (int iy = 0; iy < s.grid.n; ++iy)
    for (int ix = 0; ix < s.grid.n; ++ix) {
      const double x = s.grid.coord(ix), y = s.grid.coord(iy);
      const int i = iy * s.grid.n + ix;
      if (x * x + y * y <= r2)
        EXPECT_NEAR(sa[i], sf[i], 1e-20);
      else
        EXPECT_EQ(sa[i], 0.0);
    }
}

TEST(ZonalDm, RejectsBadParameters) {
  AlignedSetup s;
  ZonalDmParams p;
  p.coupling = 1.0;
  EXPECT_THROW(ZonalDmModel(s.grid, s.diameter, p), ConfigError);
  p = {};
  p.actuators_across = 1;
  EXPECT_THROW(ZonalDmModel(s.grid, s.diameter, p), ConfigError);
  p = {};
  p.stroke = 0;
  EXPECT_THROW(ZonalDmModel(s.grid, s.diameter, p), ConfigError);
}

}  // namespace
}  // namespace sapps
