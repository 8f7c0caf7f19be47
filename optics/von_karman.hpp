#pragma once
// Von Kármán turbulence theory: phase PSD, covariance, structure function and the expected
// residual phase variance over a circular aperture after removing piston or piston+tip/tilt.
//
// Units: the phase is in radians at one wavelength λ, and r0 is the Fried parameter at that λ.
// Spatial frequencies f are in cycles per metre, distances in metres.
//   Φ(f)  = 0.0229 · r0^(-5/3) · (f² + 1/L0²)^(-11/6)                        (HCIPy "per Hz" PSD)
//   C(r)  = (L0/r0)^(5/3) · Γ(11/6)/(2^(5/6) π^(8/3)) · (24/5 Γ(6/5))^(5/6) · x^(5/6) K_{5/6}(x),
//           x = 2πr/L0                                                      (A§4.2)
//   D(r)  = 2 (C(0) - C(r)), C(0) = its finite limit at x -> 0.
// The rounded PSD constant 0.0229 makes ∫Φ d²f exceed C(0) by 0.02 % (the exact value is
// 0.0228956); both are kept as the reference writes them.
#include <cstddef>

namespace sapps {

// Fried parameter at `lambda` for a Fried parameter r0_ref given at lambda_ref (r0 ∝ λ^(6/5)).
double r0_at(double r0_ref, double lambda_ref, double lambda);
// Integrated Cn² (m^(1/3)) of a layer whose Fried parameter at `lambda` is r0:
// Cn² = r0^(-5/3) / (0.423 k²), k = 2π/λ (A§1.6).
double cn2_from_r0(double r0, double lambda);
// Inverse of cn2_from_r0: r0 = (0.423 k² Cn²)^(-3/5).
double r0_from_cn2(double cn2, double lambda);

// Filters of the Zernike projections for an aperture of diameter D, as functions of
// x = π f D (Noll 1976): |Q1|² = [2 J1(x)/x]², |Q2|² + |Q3|² = 4 [2 J2(x)/x]².
// residual_filter_* = 1 - Σ|Q_j|², evaluated by a power series for small x so that the
// cancellation near x = 0 costs no precision.
double piston_filter(double x);
double tiptilt_filter(double x);
double residual_filter_piston(double x);
double residual_filter_piston_tiptilt(double x);

struct VonKarman {
  double r0;  // Fried parameter (m) at the wavelength of the phase
  double L0;  // outer scale (m)

  VonKarman(double r0_, double L0_);

  double psd(double f) const;                    // Φ(f), rad² m²
  double covariance(double r) const;             // C(r), rad²
  // out[i] = covariance(r[i]) for i < count, bit-identical, several times faster per value.
  void covariances(const double* r, std::size_t count, double* out) const;
  double variance() const { return covariance(0.0); }
  double structure_function(double r) const;    // D(r), rad², accurate also for r << L0
  double psd_variance() const;                   // ∫Φ d²f in closed form (= 0.0229·6π/5·L0^(5/3)/r0^(5/3))

  // Expected spatial variance over a disk of diameter D, piston removed (mean subtracted) and
  // piston + tip/tilt removed (least-squares plane): ∫ Φ(f) (1 - Σ|Q_j(f)|²) d²f, integrated
  // numerically (Gauss-Legendre, geometric near f = 0, analytic f^(-11/3) tail).
  double variance_piston_removed(double D) const;
  double variance_tiptilt_removed(double D) const;
  // ∫ Φ(f) g(π f D) d²f for an arbitrary radial filter g (the machinery of the two above).
  template <class Filter>
  double filtered_variance(double D, Filter g) const;
};

}  // namespace sapps

// ---------------------------------------------------------------------------------------------
// Implementation of the template (kept here so that tests can integrate their own filters).
#include <algorithm>
#include <cmath>

namespace sapps {

namespace detail {
// 16-point Gauss-Legendre nodes and weights on [-1, 1] (positive half).
inline constexpr double kGl16x[8] = {0.0950125098376374, 0.2816035507792589, 0.4580167776572274,
                                     0.6178762444026438, 0.7554044083550030, 0.8656312023878318,
                                     0.9445750230732326, 0.9894009349916499};
inline constexpr double kGl16w[8] = {0.1894506104550685, 0.1826034150449236, 0.1691565193950025,
                                     0.1495959888165767, 0.1246289712555339, 0.0951585116824928,
                                     0.0622535239386479, 0.0271524594117541};
template <class F>
double gauss_legendre16(double a, double b, F f) {
  const double mid = 0.5 * (a + b), half = 0.5 * (b - a);
  double sum = 0;
  for (int k = 0; k < 8; ++k) sum += kGl16w[k] * (f(mid - half * kGl16x[k]) + f(mid + half * kGl16x[k]));
  return sum * half;
}
}  // namespace detail

template <class Filter>
double VonKarman::filtered_variance(double D, Filter g) const {
  // Integrate over x = π f D: d²f = 2π f df = 2π x dx / (π D)².
  const double to_f = 1.0 / (M_PI * D);
  auto integrand = [&](double x) { return psd(x * to_f) * g(x) * 2.0 * M_PI * x * to_f * to_f; };
  // Near 0 the PSD changes on the scale x0 = π D / L0: geometric segments from x0/1024 up to π/2,
  // then segments of π/2 (about a quarter of the Bessel period) up to x_end ≈ 7850.
  const double x0 = M_PI * D / L0;
  const double h = 0.5 * M_PI;
  constexpr int kSegments = 5000;
  double sum = 0;
  double a = 0;
  double b = std::min(x0 / 1024.0, h);
  while (b < h) {
    sum += detail::gauss_legendre16(a, b, integrand);
    a = b;
    b = 2 * b;
  }
  sum += detail::gauss_legendre16(a, h, integrand);
  for (int k = 1; k <= kSegments; ++k) sum += detail::gauss_legendre16(k * h, (k + 1) * h, integrand);
  // Tail beyond f_end (f >> 1/L0, so Φ ≈ 0.0229 r0^(-5/3) f^(-11/3)), with the filter taken at its
  // value at x_end (≈ 1 for residual filters, ≈ 0 for projection filters):
  // ∫_{f_end}^∞ 0.0229 r0^(-5/3) f^(-11/3) 2π f df = 0.0229 r0^(-5/3) 2π (3/5) f_end^(-5/3).
  const double x_end = (kSegments + 1) * h;
  const double f_end = x_end * to_f;
  sum += 0.0229 * std::pow(r0, -5.0 / 3.0) * 2.0 * M_PI * 0.6 * std::pow(f_end, -5.0 / 3.0) * g(x_end);
  return sum;
}

}  // namespace sapps
