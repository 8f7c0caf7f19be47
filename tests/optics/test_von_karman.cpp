// Von Kármán theory: units, closed forms, limits and the Zernike filter normalisation.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/error.hpp"
#include "optics/von_karman.hpp"

namespace sapps {
namespace {

// 2 (24/5 Γ(6/5))^(5/6): Fried's 6.88.
double kolmogorov_structure_constant() { return 2.0 * std::pow(24.0 / 5.0 * std::tgamma(6.0 / 5.0), 5.0 / 6.0); }

// ∫_0^∞ x^(-μ) J_ν(x)² dx (Mellin transform, analytically continued; valid for the combinations
// used below): Γ(μ) Γ(ν + (1-μ)/2) / (2^μ Γ((1+μ)/2)² Γ(ν + (1+μ)/2)).
double bessel_square_moment(double mu, double nu) {
  return std::tgamma(mu) * std::tgamma(nu + (1 - mu) / 2) /
         (std::pow(2.0, mu) * std::pow(std::tgamma((1 + mu) / 2), 2) * std::tgamma(nu + (1 + mu) / 2));
}

TEST(VonKarman, FriedParameterScalingAndCn2) {
  // Spec §1.6: r0 = 0.10 m at 2.2 µm is Cn² = 1.3453e-11; 0.25 m is 2.9213e-12;
  // at 1.5 µm r0 scales by (1.5/2.2)^(6/5) = 0.631542.
  EXPECT_NEAR(cn2_from_r0(0.10, 2.2e-6), 1.3453e-11, 1e-15);
  EXPECT_NEAR(cn2_from_r0(0.25, 2.2e-6), 2.9213e-12, 1e-16);
  EXPECT_NEAR(r0_at(0.10, 2.2e-6, 1.5e-6), 0.0631542, 1e-7);  // A§1.6 rounds the factor to 0.631533
  EXPECT_NEAR(r0_at(0.25, 2.2e-6, 1.5e-6), 0.1578855202697057, 1e-12);
  // Round trip, and Cn² is achromatic: the same Cn² gives r0 at another λ by the 6/5 law.
  const double cn2 = cn2_from_r0(0.1, 2.2e-6);
  EXPECT_NEAR(r0_from_cn2(cn2, 2.2e-6), 0.1, 1e-14);
  EXPECT_NEAR(r0_from_cn2(cn2, 1.5e-6), r0_at(0.1, 2.2e-6, 1.5e-6), 1e-14);
  // Cn² = 1 at λ = 1 m gives r0 = 0.184663 m (A§4.2).
  EXPECT_NEAR(r0_from_cn2(1.0, 1.0), 0.184663, 1e-6);
  EXPECT_THROW(cn2_from_r0(-1, 1e-6), InputError);
  EXPECT_THROW(r0_at(0.1, 0, 1e-6), InputError);
  EXPECT_THROW(VonKarman(0.1, 0.0), InputError);
}

TEST(VonKarman, VarianceClosedFormsAgree) {
  const VonKarman vk(0.1, 10.0);
  // ∫Φ d²f numerically equals its closed form 0.0229·6π/5·(L0/r0)^(5/3).
  EXPECT_NEAR(vk.filtered_variance(0.5, [](double) { return 1.0; }) / vk.psd_variance(), 1.0, 1e-6);
  // C(0) from the covariance formula differs from ∫Φ only by the rounding of 0.0229 (exact
  // constant 0.0228956): about 0.02 %.
  EXPECT_NEAR(vk.variance() / vk.psd_variance(), 1.0, 2e-3);
  EXPECT_NE(vk.variance() / vk.psd_variance(), 1.0);
  // Scaling: C ∝ r0^(-5/3).
  EXPECT_NEAR(VonKarman(0.05, 10).variance() / vk.variance(), std::pow(2.0, 5.0 / 3.0), 1e-12);
}

TEST(VonKarman, StructureFunctionConsistentWithCovariance) {
  const VonKarman vk(0.1, 10.0);
  // Where 2(C(0) - C(r)) has no cancellation problem it equals the series-based D(r), on both
  // sides of the series/Bessel switch at 2πr/L0 = 1.
  for (double r : {0.05, 0.3, 1.0, 10.0 / (2 * M_PI) * 0.999, 10.0 / (2 * M_PI) * 1.001, 3.0, 20.0}) {
    const double direct = 2 * (vk.variance() - vk.covariance(r));
    EXPECT_NEAR(vk.structure_function(r) / direct, 1.0, 1e-9) << "r = " << r;
  }
  // Large r: D -> 2 C(0).
  EXPECT_NEAR(vk.structure_function(1000.0) / (2 * vk.variance()), 1.0, 1e-12);
  EXPECT_EQ(vk.structure_function(0.0), 0.0);
  // Kolmogorov limit for r << L0: 6.88 (r/r0)^(5/3), the correction being O((r/L0)^(1/3)).
  const VonKarman kolmo(0.1, 1e9);
  for (double r : {1e-3, 1e-2, 0.1}) {
    const double k = kolmogorov_structure_constant() * std::pow(r / 0.1, 5.0 / 3.0);
    EXPECT_NEAR(kolmo.structure_function(r) / k, 1.0, 2e-3) << "r = " << r;
  }
  // With L0 = 10 m the outer scale already lowers D at 1 cm by ~15 %.
  EXPECT_LT(vk.structure_function(0.01), 0.9 * kolmogorov_structure_constant() * std::pow(0.1, 5.0 / 3.0));
}

// C(r) as the original code evaluated it, with tgamma per series term: the roundings are spelled
// out (the one fused multiply-add its compiler formed, the out-of-line deficit), so that the fast
// implementation can be held to bit equality.
double covariance_with_tgamma_per_term(double r0, double L0, double r) {
  const double nu = 5.0 / 6.0;
  const double c = std::tgamma(11.0 / 6.0) / (std::pow(2.0, 5.0 / 6.0) * std::pow(M_PI, 8.0 / 3.0)) *
                   std::pow(24.0 / 5.0 * std::tgamma(6.0 / 5.0), 5.0 / 6.0);
  const double pre = std::pow(L0 / r0, 5.0 / 3.0) * c;
  const double g0 = std::pow(2.0, nu - 1.0) * std::tgamma(nu);
  const double x = 2.0 * M_PI * std::abs(r) / L0;
  if (x == 0.0) return pre * g0;
  if (x >= 1.0) return pre * std::pow(x, nu) * std::cyl_bessel_k(nu, x);
  const double q = 0.25 * x * x;
  double s_minus = 0, s_plus = 0, qk = 1.0, kfact = 1.0;
  for (int k = 0; k < 16; ++k) {
    if (k > 0) {
      qk *= q;
      kfact *= k;
      s_minus += qk / (kfact * std::tgamma(k - nu + 1.0));
    }
    s_plus += qk / (kfact * std::tgamma(k + nu + 1.0));
  }
  const double sum = std::fma(-std::pow(2.0, nu), s_minus, std::pow(x, 2.0 * nu) * std::pow(2.0, -nu) * s_plus);
  volatile double deficit = M_PI / (2.0 * std::sin(nu * M_PI)) * sum;  // rounded on its own
  return pre * (g0 - deficit);
}

TEST(VonKarman, CovarianceIsBitIdenticalToTheTgammaSeries) {
  // The precomputed series constants and the batch evaluation change no bit: the infinite screen's
  // model tables this function, and its ill-conditioned solve would amplify any change ~1e8 times.
  for (const auto& [r0, L0] : {std::pair{1.0, 10.0}, std::pair{0.0631542, 25.0}, std::pair{0.3, 3.0}}) {
    const VonKarman vk(r0, L0);
    std::vector<double> r;
    for (int dx = 0; dx <= 60; ++dx)
      for (int dy = 0; dy < 60; ++dy) r.push_back(0.5 / 240 * 4 * std::sqrt(double(dx * dx + dy * dy)));
    for (int i = 0; i < 400; ++i) r.push_back(1e-6 * std::pow(1.05, i) * (i % 2 ? 1 : -1));  // up to ~300 m
    std::vector<double> batch(r.size());
    vk.covariances(r.data(), r.size(), batch.data());
    int mismatches = 0, batch_mismatches = 0;
    for (size_t i = 0; i < r.size(); ++i) {
      const double ref = covariance_with_tgamma_per_term(r0, L0, r[i]);
      mismatches += vk.covariance(r[i]) != ref;
      batch_mismatches += batch[i] != ref;
    }
    EXPECT_EQ(mismatches, 0) << "r0 = " << r0 << ", L0 = " << L0;
    EXPECT_EQ(batch_mismatches, 0) << "r0 = " << r0 << ", L0 = " << L0;
  }
}

TEST(VonKarman, ZernikeFilterNormalisation) {
  // Parseval: Q_j is the Fourier transform of Z_j W / A, so ∫|Q_j|² d²f = 1/A (A = πD²/4).
  // Independent quadrature: composite Simpson in x = π f D, d²f = 2π x dx / (π D)², plus the
  // tail beyond x_max from the asymptotic mean of J_n(x)² ≈ 1/(π x): [2J1/x]² -> 4/(π x³),
  // 4 [2J2/x]² -> 16/(π x³), so ∫_{x_max}^∞ g x dx = c/(π x_max) with c = 4 or 16.
  const double D = 0.5, area = M_PI * D * D / 4;
  auto integrate = [&](auto g, double c) {
    const int steps = 400000;
    const double xmax = 4000.0, h = xmax / steps;
    double s = 0;
    for (int i = 0; i <= steps; ++i) {
      const double x = i * h;
      const double w = (i == 0 || i == steps) ? 1 : (i % 2 ? 4 : 2);
      s += w * g(x) * x;
    }
    return (s * h / 3 + c / (M_PI * xmax)) * 2 * M_PI / (M_PI * D * M_PI * D);
  };
  EXPECT_NEAR(integrate([](double x) { return piston_filter(x); }, 4.0) * area, 1.0, 2e-5);
  EXPECT_NEAR(integrate([](double x) { return tiptilt_filter(x); }, 16.0) * area, 2.0, 4e-5);  // two modes
  // Small-x behaviour: 1 - |Q1|² = x²/4 - ..., and tip/tilt removal cancels the x² term.
  EXPECT_NEAR(residual_filter_piston(1e-3) / (0.25e-6), 1.0, 1e-6);
  EXPECT_NEAR(residual_filter_piston_tiptilt(1e-2) / residual_filter_piston_tiptilt(2e-2), 1.0 / 16, 1e-4);
  // Series and direct forms agree where both are accurate.
  for (double x : {1.0, 1.5, 1.999}) {
    EXPECT_NEAR(residual_filter_piston(x), 1 - piston_filter(x), 1e-13);
    EXPECT_NEAR(residual_filter_piston_tiptilt(x), 1 - piston_filter(x) - tiptilt_filter(x), 1e-13);
  }
}

TEST(VonKarman, KolmogorovResidualVariancesMatchAnalyticValues) {
  // For L0 -> ∞: σ² = 0.0229·2π·π^(5/3)·(D/r0)^(5/3)·∫ x^(-8/3) (1 - Σ|Q|²) dx, and the integrals
  // follow from the Mellin moments of J1² and J2²: -4 M(14/3, 1) and -4 M(14/3, 1) - 16 M(14/3, 2).
  // (Noll's rounded 1.0299 and 0.134 correspond to 1.0326 and 0.13469 with 0.0229.)
  const double c = 0.0229 * 2 * M_PI * std::pow(M_PI, 5.0 / 3.0);
  const double piston = c * -4 * bessel_square_moment(14.0 / 3, 1);
  const double tiptilt = piston - c * 16 * bessel_square_moment(14.0 / 3, 2);
  EXPECT_NEAR(piston, 1.0326, 1e-4);
  EXPECT_NEAR(tiptilt, 0.13469, 1e-5);
  const VonKarman vk(0.1, 1e13);
  const double scale = std::pow(0.5 / 0.1, 5.0 / 3.0);
  EXPECT_NEAR(vk.variance_tiptilt_removed(0.5) / scale / tiptilt, 1.0, 1e-6);
  // The piston-removed variance still feels L0 as (D/L0)^(1/3) ~ 3e-5.
  EXPECT_NEAR(vk.variance_piston_removed(0.5) / scale / piston, 1.0, 2e-4);
}

TEST(VonKarman, ReferenceSetupValues) {
  // D = 0.5 m, L0 = 10 m, r0 at 1.5 µm for 0.25 m and 0.10 m at 2.2 µm. The reference's 200-screen
  // means (statistics.json) are 0.907 ± 0.028 and 4.11 ± 0.14 (tip/tilt removed), 4.08 ± 0.22 and
  // 20.06 ± 1.23 (piston removed). These are the theory values the screen tests compare with.
  const VonKarman a(r0_at(0.25, 2.2e-6, 1.5e-6), 10.0), b(r0_at(0.10, 2.2e-6, 1.5e-6), 10.0);
  EXPECT_NEAR(a.variance_tiptilt_removed(0.5), 0.9090, 5e-4);
  EXPECT_NEAR(b.variance_tiptilt_removed(0.5), 4.1860, 2e-3);
  EXPECT_NEAR(a.variance_piston_removed(0.5), 3.8598, 2e-3);
  EXPECT_NEAR(b.variance_piston_removed(0.5), 17.776, 1e-2);
  // The outer scale matters: the Kolmogorov values are 0.915 and 7.03.
  EXPECT_LT(a.variance_piston_removed(0.5), 0.6 * 1.0326 * std::pow(0.5 / a.r0, 5.0 / 3.0));
}

}  // namespace
}  // namespace sapps
