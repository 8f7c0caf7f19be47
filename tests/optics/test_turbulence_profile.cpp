// Cn² and wind profiles and their slant-path integrals (optics/turbulence_profile.hpp) against the
// closed forms: the HV integral term by term, r0 ∝ λ^(6/5) (sec ζ)^(−3/5), HV 5/7's r0 ≈ 5 cm at
// 0.5 µm, the one-layer Greenwood frequency 0.426 v/r0, and layers that keep r0 and f_G.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/error.hpp"
#include "optics/turbulence_profile.hpp"

namespace sapps {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(TurbulenceProfile, HufnagelValleyIntegralIsItsClosedForm) {
  const HufnagelValley hv;
  const double closed = hufnagel_valley_integral(hv);
  EXPECT_NEAR(integrate_profile(hv, {}, 0, 60000).cn2, closed, 1e-9 * closed);
  // Term by term: A·100 m (ground), 2.7e-16·1500 m, and 0.00594 (21/27)² 1e-50 10! 1000^11.
  const double w = 21.0 / 27.0;
  EXPECT_NEAR(closed, 1.7e-14 * 100 + 2.7e-16 * 1500 + 0.00594 * w * w * 1e-50 * 3628800.0 * 1e33, 1e-25);
  EXPECT_NEAR(hufnagel_valley_cn2(0, hv), 1.7e-14 + 2.7e-16, 1e-30);
}

TEST(TurbulenceProfile, FriedParameterOfHv57AndItsScalings) {
  const double mu0 = hufnagel_valley_integral();
  const double r0 = fried_parameter(mu0, 0.5e-6, 0);
  EXPECT_NEAR(r0, 0.05, 0.002);  // HV 5/7: "5 cm at 0.5 µm"
  const double k = 2 * kPi / 0.5e-6;
  EXPECT_NEAR(r0, std::pow(0.423 * k * k * mu0, -0.6), 1e-15);
  // r0 ∝ (sec ζ)^(−3/5) and ∝ λ^(6/5).
  EXPECT_NEAR(fried_parameter(mu0, 0.5e-6, kPi / 3) / r0, std::pow(2.0, -0.6), 1e-12);
  EXPECT_NEAR(fried_parameter(mu0, 1.55e-6, 0) / r0, std::pow(1.55 / 0.5, 1.2), 1e-12);
  // θ0 of HV 5/7 at 0.5 µm is about 7 µrad.
  EXPECT_NEAR(isoplanatic_angle(integrate_profile({}, {}, 0, 30000).cn2_h53, 0.5e-6, 0), 7e-6, 0.7e-6);
}

TEST(TurbulenceProfile, OneLayerGreenwoodFrequencyIsTheClosedForm) {
  // Constant wind: the Bufton jet switched off.
  BuftonWind still;
  still.peak = 0;
  still.ground = 12.0;
  const ProfileIntegrals i = integrate_profile({}, still, 0, 30000);
  EXPECT_NEAR(i.cn2_v53, i.cn2 * std::pow(12.0, 5.0 / 3), 1e-9 * i.cn2_v53);
  const double lambda = 1.55e-6, zeta = 0.4;
  const double r0 = fried_parameter(i.cn2, lambda, zeta), fg = greenwood_frequency(i.cn2_v53, lambda, zeta);
  EXPECT_NEAR(fg * r0 / 12.0, std::pow(0.102 / 0.423, 0.6), 1e-12);  // 0.4259
  EXPECT_NEAR(std::pow(0.102 / 0.423, 0.6), 0.427, 1.5e-3);  // the textbook 0.427, from rounded constants
}

TEST(TurbulenceProfile, BuftonWindHasItsJetAt9400m) {
  EXPECT_DOUBLE_EQ(bufton_wind(9400), 35.0);
  EXPECT_NEAR(bufton_wind(0), 5 + 30 * std::exp(-std::pow(9400.0 / 4800, 2)), 1e-12);
  EXPECT_LT(bufton_wind(20000), bufton_wind(12000));
}

TEST(TurbulenceProfile, LayersKeepRzeroAndGreenwood) {
  const HufnagelValley hv;
  const BuftonWind wind;
  const ProfileIntegrals whole = integrate_profile(hv, wind, 0, 30000);
  for (int count : {1, 3, 5, 8}) {
    const auto layers = profile_layers(count, hv, wind, 30000);
    ASSERT_EQ(int(layers.size()), count);
    double fractions = 0, v53 = 0, previous_altitude = -1;
    for (const TurbulenceLayer& l : layers) {
      EXPECT_GT(l.fraction, 0);
      EXPECT_GT(l.altitude, previous_altitude);
      previous_altitude = l.altitude;
      fractions += l.fraction;
      v53 += l.fraction * std::pow(l.speed, 5.0 / 3);
    }
    EXPECT_NEAR(fractions, 1.0, 1e-14) << count;
    // f_G of the layers is the profile's (the layers' speeds are its Cn²-weighted v^(5/3) means).
    EXPECT_NEAR(greenwood_frequency(v53 * whole.cn2, 1.55e-6, 0), greenwood_frequency(whole.cn2_v53, 1.55e-6, 0),
                1e-9 * greenwood_frequency(whole.cn2_v53, 1.55e-6, 0))
        << count;
  }
  // HV 5/7's ground layer holds most of Cn²: the lowest of 5 octave bins (0 … 1.875 km) about 3/4.
  const auto five = profile_layers(5, hv, wind);
  EXPECT_GT(five.front().fraction, 0.7);
  EXPECT_LT(five.front().altitude, 400);
  EXPECT_THROW(profile_layers(0, hv, wind), InputError);
}

}  // namespace
}  // namespace sapps
