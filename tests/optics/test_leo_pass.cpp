// The LEO pass geometry (optics/leo_pass.hpp) against closed forms: the orbital period, an overhead
// pass's slant range H and slew rate v/H at closest approach, the slant range at any elevation, the
// elevation limits of the pass, and the slew rate as the derivative of the elevation in the orbital plane.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/error.hpp"
#include "optics/leo_pass.hpp"

namespace sapps {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(LeoPass, OverheadPassClosedForms) {
  const LeoPass pass;  // 500 km, overhead, from 10° elevation
  const LeoPassParams& p = pass.params();
  const double a = p.earth_radius + p.altitude;
  EXPECT_NEAR(2 * kPi / pass.orbital_rate(), 5668.0, 1.0);  // a 500 km orbit takes 94.5 min
  EXPECT_NEAR(pass.elevation(0), kPi / 2, 1e-12);
  EXPECT_NEAR(pass.slant_range(0), p.altitude, 1e-6);
  EXPECT_NEAR(pass.slew_rate(0), pass.orbital_rate() * a / p.altitude, 1e-12 * pass.slew_rate(0));
  // The pass runs from 10° to 10°, symmetric, the elevation falling after closest approach.
  const double T = pass.half_duration();
  EXPECT_NEAR(pass.elevation(T), p.min_elevation, 1e-10);
  EXPECT_NEAR(pass.elevation(-T), p.min_elevation, 1e-10);
  EXPECT_GT(T, 200);
  EXPECT_LT(T, 240);  // a 500 km overhead pass above 10° lasts about 7.4 minutes
  for (double t = 1; t < T; t += 17) EXPECT_LT(pass.elevation(t), pass.elevation(t - 1)) << t;
  // Slant range at elevation ε: ρ = sqrt(R² sin²ε + 2RH + H²) − R sin ε.
  for (double t : {0.0, 50.0, 150.0, 250.0}) {
    const double s = std::sin(pass.elevation(t)), R = p.earth_radius, H = p.altitude;
    EXPECT_NEAR(pass.slant_range(t), std::sqrt(R * R * s * s + 2 * R * H + H * H) - R * s, 1e-5) << t;
    // Overhead, the line of sight stays in the orbital plane: its rate is |dε/dt|.
    const double h = 1e-3, rate = std::fabs(pass.elevation(t + h) - pass.elevation(t - h)) / (2 * h);
    if (t > 0) EXPECT_NEAR(pass.slew_rate(t), rate, 1e-6 * rate) << t;
  }
}

TEST(LeoPass, ALowPassIsShorterAndSlower) {
  LeoPassParams low;
  low.max_elevation = 30 * kPi / 180;
  const LeoPass pass(low), overhead;
  EXPECT_NEAR(pass.elevation(0), low.max_elevation, 1e-12);
  EXPECT_LT(pass.half_duration(), overhead.half_duration());
  EXPECT_LT(pass.slew_rate(0), overhead.slew_rate(0));
  EXPECT_NEAR(pass.elevation(pass.half_duration()), low.min_elevation, 1e-10);
}

TEST(LeoPass, RefusesPassesThatCannotBe) {
  LeoPassParams p;
  p.max_elevation = 0;
  EXPECT_THROW(LeoPass{p}, InputError);
  p = {};
  p.min_elevation = p.max_elevation;
  EXPECT_THROW(LeoPass{p}, InputError);
  p = {};
  p.altitude = -1;
  EXPECT_THROW(LeoPass{p}, InputError);
}

}  // namespace
}  // namespace sapps
