#include "optics/von_karman.hpp"

#include <array>
#include <cmath>
#include <string>

#include "core/error.hpp"

namespace sapps {

namespace {

constexpr double kNu = 5.0 / 6.0;

// Γ(11/6)/(2^(5/6) π^(8/3)) · (24/5 Γ(6/5))^(5/6): the covariance prefactor for L0/r0 = 1.
double covariance_constant() {
  static const double c = std::tgamma(11.0 / 6.0) / (std::pow(2.0, 5.0 / 6.0) * std::pow(M_PI, 8.0 / 3.0)) *
                          std::pow(24.0 / 5.0 * std::tgamma(6.0 / 5.0), 5.0 / 6.0);
  return c;
}

// x^ν K_ν(x) at x = 0: 2^(ν-1) Γ(ν).
double xnuk_at_zero() {
  static const double g0 = std::pow(2.0, kNu - 1.0) * std::tgamma(kNu);
  return g0;
}

// G(0) - x^ν K_ν(x) for ν = 5/6, without cancellation for small x. From
// K_ν = π/(2 sin νπ) (I_{-ν} - I_ν):
//   x^ν K_ν(x) = π/(2 sin νπ) [2^ν Σ_k (x/2)^{2k}/(k! Γ(k-ν+1)) - x^{2ν} 2^{-ν} Σ_k (x/2)^{2k}/(k! Γ(k+ν+1))],
// whose k = 0 term of the first sum is G(0).
double xnuk_deficit(double x) {
  if (x >= 1.0) return xnuk_at_zero() - std::pow(x, kNu) * std::cyl_bessel_k(kNu, x);
  const double pre = M_PI / (2.0 * std::sin(kNu * M_PI));
  const double q = 0.25 * x * x;  // (x/2)^2
  double s_minus = 0, s_plus = 0;
  double qk = 1.0;  // (x/2)^{2k}
  double kfact = 1.0;
  for (int k = 0; k < 16; ++k) {
    if (k > 0) {
      qk *= q;
      kfact *= k;
      s_minus += qk / (kfact * std::tgamma(k - kNu + 1.0));
    }
    s_plus += qk / (kfact * std::tgamma(k + kNu + 1.0));
  }
  return pre * (-std::pow(2.0, kNu) * s_minus + std::pow(x, 2.0 * kNu) * std::pow(2.0, -kNu) * s_plus);
}

// Power-series coefficients, in y = x²/4, of 1 - a² and 1 - a² - 4 b², where
// a = 2 J1(x)/x = Σ (-1)^k y^k / (k! (k+1)!) and b = 2 J2(x)/x = (x/2) Σ (-1)^k y^k / (k! (k+2)!).
constexpr int kSeriesTerms = 24;
struct FilterSeries {
  std::array<double, kSeriesTerms> piston{};   // 1 - a²
  std::array<double, kSeriesTerms> tiptilt{};  // 1 - a² - 4 b²
  FilterSeries() {
    std::array<double, kSeriesTerms> alpha{}, beta{};
    for (int k = 0; k < kSeriesTerms; ++k) {
      const double sign = (k % 2) ? -1.0 : 1.0;
      alpha[k] = sign / (std::tgamma(k + 1.0) * std::tgamma(k + 2.0));
      beta[k] = sign / (std::tgamma(k + 1.0) * std::tgamma(k + 3.0));
    }
    for (int k = 0; k < kSeriesTerms; ++k) {
      double aa = 0, bb = 0;
      for (int i = 0; i <= k; ++i) aa += alpha[i] * alpha[k - i];
      // 4 b² = 4 y β(y)²: the coefficient of y^k is 4 Σ_{i+j=k-1} β_i β_j.
      for (int i = 0; i <= k - 1; ++i) bb += beta[i] * beta[k - 1 - i];
      piston[k] = (k == 0 ? 1.0 : 0.0) - aa;
      tiptilt[k] = piston[k] - 4.0 * bb;
    }
  }
};

const FilterSeries& filter_series() {
  static const FilterSeries s;
  return s;
}

double horner(const std::array<double, kSeriesTerms>& c, double y) {
  double v = 0;
  for (int k = kSeriesTerms - 1; k >= 0; --k) v = v * y + c[k];
  return v;
}

void require_positive(double v, const char* what, const char* where) {
  if (!(v > 0) || !std::isfinite(v))
    throw InputError(std::string(where) + ": " + what + " must be positive and finite, got " + std::to_string(v));
}

}  // namespace

double r0_at(double r0_ref, double lambda_ref, double lambda) {
  require_positive(r0_ref, "r0_ref", "r0_at");
  require_positive(lambda_ref, "lambda_ref", "r0_at");
  require_positive(lambda, "lambda", "r0_at");
  return r0_ref * std::pow(lambda / lambda_ref, 6.0 / 5.0);
}

double cn2_from_r0(double r0, double lambda) {
  require_positive(r0, "r0", "cn2_from_r0");
  require_positive(lambda, "lambda", "cn2_from_r0");
  const double k = 2.0 * M_PI / lambda;
  return std::pow(r0, -5.0 / 3.0) / (0.423 * k * k);
}

double r0_from_cn2(double cn2, double lambda) {
  require_positive(cn2, "cn2", "r0_from_cn2");
  require_positive(lambda, "lambda", "r0_from_cn2");
  const double k = 2.0 * M_PI / lambda;
  return std::pow(0.423 * k * k * cn2, -3.0 / 5.0);
}

double piston_filter(double x) {
  if (x < 1e-8) return 1.0;
  const double a = 2.0 * std::cyl_bessel_j(1.0, x) / x;
  return a * a;
}

double tiptilt_filter(double x) {
  if (x < 1e-8) return 0.25 * x * x;
  const double b = 2.0 * std::cyl_bessel_j(2.0, x) / x;
  return 4.0 * b * b;
}

double residual_filter_piston(double x) {
  if (x < 2.0) return horner(filter_series().piston, 0.25 * x * x);
  return 1.0 - piston_filter(x);
}

double residual_filter_piston_tiptilt(double x) {
  if (x < 2.0) return horner(filter_series().tiptilt, 0.25 * x * x);
  return 1.0 - piston_filter(x) - tiptilt_filter(x);
}

VonKarman::VonKarman(double r0_, double L0_) : r0(r0_), L0(L0_) {
  require_positive(r0, "r0", "VonKarman");
  require_positive(L0, "L0", "VonKarman");
}

double VonKarman::psd(double f) const {
  return 0.0229 * std::pow(r0, -5.0 / 3.0) * std::pow(f * f + 1.0 / (L0 * L0), -11.0 / 6.0);
}

double VonKarman::psd_variance() const { return 0.0229 * 1.2 * M_PI * std::pow(L0 / r0, 5.0 / 3.0); }

double VonKarman::covariance(double r) const {
  const double pre = std::pow(L0 / r0, 5.0 / 3.0) * covariance_constant();
  const double x = 2.0 * M_PI * std::abs(r) / L0;
  if (x == 0.0) return pre * xnuk_at_zero();
  if (x < 1.0) return pre * (xnuk_at_zero() - xnuk_deficit(x));
  return pre * std::pow(x, kNu) * std::cyl_bessel_k(kNu, x);
}

double VonKarman::structure_function(double r) const {
  const double pre = std::pow(L0 / r0, 5.0 / 3.0) * covariance_constant();
  const double x = 2.0 * M_PI * std::abs(r) / L0;
  if (x == 0.0) return 0.0;
  return 2.0 * pre * xnuk_deficit(x);
}

double VonKarman::variance_piston_removed(double D) const {
  require_positive(D, "D", "VonKarman::variance_piston_removed");
  return filtered_variance(D, residual_filter_piston);
}

double VonKarman::variance_tiptilt_removed(double D) const {
  require_positive(D, "D", "VonKarman::variance_tiptilt_removed");
  return filtered_variance(D, residual_filter_piston_tiptilt);
}

}  // namespace sapps
