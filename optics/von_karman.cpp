#include "optics/von_karman.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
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

// The constants of the small-x series below, computed once: the denominators k! Γ(k ∓ ν + 1)
// (the same products, in the same order, as a direct evaluation, so values are bit-identical to
// calling tgamma per term) and the powers of 2. The model of the infinite screen evaluates the
// covariance ~10⁴-10⁵ times; tgamma per term made that its largest cost.
constexpr int kDeficitTerms = 16;
struct DeficitSeries {
  double pre;                        // π/(2 sin νπ)
  double two_nu, two_minus_nu;       // 2^ν, 2^(-ν)
  double den_minus[kDeficitTerms];   // k! Γ(k-ν+1), k >= 1 (index 0 unused)
  double den_plus[kDeficitTerms];    // k! Γ(k+ν+1)
  DeficitSeries() {
    pre = M_PI / (2.0 * std::sin(kNu * M_PI));
    two_nu = std::pow(2.0, kNu);
    two_minus_nu = std::pow(2.0, -kNu);
    double kfact = 1.0;
    den_minus[0] = 0.0;
    for (int k = 0; k < kDeficitTerms; ++k) {
      if (k > 0) {
        kfact *= k;
        den_minus[k] = kfact * std::tgamma(k - kNu + 1.0);
      }
      den_plus[k] = kfact * std::tgamma(k + kNu + 1.0);
    }
  }
};
const DeficitSeries& deficit_series() {
  static const DeficitSeries s;
  return s;
}

// v, opaque to the optimiser: an expression that uses it cannot be contracted with the one that
// produced it (a fused multiply-add would round differently).
inline double rounded(double v) {
#if defined(__GNUC__) && defined(__x86_64__)
  asm("" : "+x"(v));
  return v;
#else
  volatile double w = v;
  return w;
#endif
}

// 2^ν s₋ - x^{2ν} 2^{-ν} s₊ with the one fused multiply-add that the compiler formed in the
// original expression (made explicit so that every caller rounds the same way).
inline double combine(const DeficitSeries& c, double s_minus, double s_plus, double x) {
  return std::fma(-c.two_nu, s_minus, std::pow(x, 2.0 * kNu) * c.two_minus_nu * s_plus);
}

// G(0) - x^ν K_ν(x) for ν = 5/6, without cancellation for small x. From
// K_ν = π/(2 sin νπ) (I_{-ν} - I_ν):
//   x^ν K_ν(x) = π/(2 sin νπ) [2^ν Σ_k (x/2)^{2k}/(k! Γ(k-ν+1)) - x^{2ν} 2^{-ν} Σ_k (x/2)^{2k}/(k! Γ(k+ν+1))],
// whose k = 0 term of the first sum is G(0).
double xnuk_deficit(double x) {
  if (x >= 1.0) return xnuk_at_zero() - std::pow(x, kNu) * std::cyl_bessel_k(kNu, x);
  const DeficitSeries& c = deficit_series();
  const double q = 0.25 * x * x;  // (x/2)^2
  double s_minus = 0, s_plus = 0;
  double qk = 1.0;  // (x/2)^{2k}
  for (int k = 0; k < kDeficitTerms; ++k) {
    if (k > 0) {
      qk *= q;
      s_minus += qk / c.den_minus[k];
    }
    s_plus += qk / c.den_plus[k];
  }
  return c.pre * combine(c, s_minus, s_plus, x);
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
  if (x < 1.0) {
    double out;
    covariances(&r, 1, &out);  // the series with the same roundings as the batch
    return out;
  }
  return pre * std::pow(x, kNu) * std::cyl_bessel_k(kNu, x);
}

void VonKarman::covariances(const double* r, std::size_t count, double* out) const {
  // The same arithmetic as covariance(r), element by element, with the series loop interchanged
  // (terms outer, points inner) so that the divisions vectorise. IEEE division and multiplication
  // give the same result in a vector lane as in scalar code, so the values are identical.
  const double pre = std::pow(L0 / r0, 5.0 / 3.0) * covariance_constant();
  const DeficitSeries& c = deficit_series();
  const double g0 = xnuk_at_zero();
  constexpr std::size_t kChunk = 64;
  double x[kChunk], q[kChunk], qk[kChunk], s_minus[kChunk], s_plus[kChunk];
  for (std::size_t i0 = 0; i0 < count; i0 += kChunk) {
    const std::size_t m = std::min(kChunk, count - i0);
    for (std::size_t i = 0; i < m; ++i) {
      x[i] = 2.0 * M_PI * std::abs(r[i0 + i]) / L0;
      q[i] = 0.25 * x[i] * x[i];
      qk[i] = 1.0;
      s_minus[i] = 0.0;
      s_plus[i] = 1.0 / c.den_plus[0];  // k = 0: qk = 1
    }
    for (int k = 1; k < kDeficitTerms; ++k) {
      const double dm = c.den_minus[k], dp = c.den_plus[k];
      for (std::size_t i = 0; i < m; ++i) {
        qk[i] *= q[i];
        s_minus[i] += qk[i] / dm;
        s_plus[i] += qk[i] / dp;
      }
    }
    for (std::size_t i = 0; i < m; ++i) {
      const double xi = x[i];
      if (xi == 0.0) {
        out[i0 + i] = pre * g0;
      } else if (xi < 1.0) {
        // G(0) - deficit, rounded as two operations (as the original code, which called the
        // deficit out of line): the barrier keeps the compiler from fusing them.
        const double deficit = rounded(c.pre * combine(c, s_minus[i], s_plus[i], xi));
        out[i0 + i] = pre * (g0 - deficit);
      } else {
        out[i0 + i] = pre * std::pow(xi, kNu) * std::cyl_bessel_k(kNu, xi);
      }
    }
  }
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
