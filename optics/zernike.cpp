#include "optics/zernike.hpp"

#include <cmath>
#include <cstdlib>

#include "core/error.hpp"

namespace sapps {

std::pair<int, int> noll_to_nm(int j) {
  if (j < 1) throw InputError("noll_to_nm: Noll index must be >= 1, got " + std::to_string(j));
  int n = 0;
  while ((n + 1) * (n + 2) / 2 < j) ++n;
  const int k = j - n * (n + 1) / 2;  // 1..n+1 within the radial order
  // |m| takes values of n's parity; the k-th entry in increasing |m| (each nonzero |m| twice).
  int m = (n % 2 == 0) ? 2 * (k / 2) : 2 * ((k - 1) / 2) + 1;
  // Even j -> cosine (m > 0), odd j -> sine (m < 0).
  if (m != 0 && j % 2 == 1) m = -m;
  return {n, m};
}

double zernike_radial(int n, int m, double rho) {
  m = std::abs(m);
  if ((n - m) % 2 != 0) return 0.0;
  double sum = 0;
  for (int k = 0; k <= (n - m) / 2; ++k) {
    const double c = ((k % 2) ? -1.0 : 1.0) * std::tgamma(n - k + 1) /
                     (std::tgamma(k + 1) * std::tgamma((n + m) / 2 - k + 1) * std::tgamma((n - m) / 2 - k + 1));
    sum += c * std::pow(rho, n - 2 * k);
  }
  return sum;
}

double zernike_value(int j, double x, double y, double diameter) {
  const auto [n, m] = noll_to_nm(j);
  const double rho = 2.0 * std::hypot(x, y) / diameter;
  if (!(rho < 1.0)) return 0.0;
  const double theta = std::atan2(y, x);
  const double radial = std::sqrt(n + 1.0) * zernike_radial(n, m, rho);
  if (m == 0) return radial;
  if (m > 0) return radial * std::sqrt(2.0) * std::cos(m * theta);
  return radial * std::sqrt(2.0) * std::sin(-m * theta);
}

namespace {

// R_n^|m|(ρ) by Kintner's recurrence in n (steps of 2 from n = |m|).
double radial_by_recurrence(int n, int m, double rho) {
  m = std::abs(m);
  const double r2 = rho * rho;
  double older = std::pow(rho, m);  // R_m^m
  if (n == m) return older;
  double old = (m + 2) * std::pow(rho, m + 2) - (m + 1) * older;  // R_{m+2}^m
  for (int k = m + 4; k <= n; k += 2) {
    const double K1 = 0.5 * (k + m) * (k - m) * (k - 2), K2 = 2.0 * k * (k - 1) * (k - 2),
                 K3 = -double(m) * m * (k - 1) - double(k) * (k - 1) * (k - 2), K4 = -0.5 * k * (k + m - 2) * (k - m - 2);
    const double next = ((K2 * r2 + K3) * old + K4 * older) / K1;
    older = old, old = next;
  }
  return old;
}

}  // namespace

std::vector<std::vector<double>> zernike_basis(const Grid& grid, int count, double diameter, int first) {
  std::vector<std::vector<double>> modes(count, std::vector<double>(grid.size(), 0.0));
  const double radius = 0.5 * diameter;
  for (int k = 0; k < count; ++k) {
    const auto [n, m] = noll_to_nm(first + k);
    if (n > kZernikeMaxPolynomialOrder) {
      const double norm = std::sqrt(n + 1.0) * (m == 0 ? 1.0 : std::sqrt(2.0));
      for (int iy = 0; iy < grid.n; ++iy) {
        const double y = grid.coord(iy) / radius;
        for (int ix = 0; ix < grid.n; ++ix) {
          const double x = grid.coord(ix) / radius;
          if (!(x * x + y * y < 1.0)) continue;  // strict, as zernike_value
          const double theta = std::atan2(y, x), angular = m == 0 ? 1.0 : m > 0 ? std::cos(m * theta) : std::sin(-m * theta);
          modes[k][iy * grid.n + ix] = norm * radial_by_recurrence(n, m, std::sqrt(x * x + y * y)) * angular;
        }
      }
      continue;
    }
    // Each low-order mode as its exact polynomial in (x, y) / R: no per-pixel factorials or angles.
    const std::vector<double> c = zernike_polynomial(first + k, n);
    for (int iy = 0; iy < grid.n; ++iy) {
      const double y = grid.coord(iy) / radius;
      for (int ix = 0; ix < grid.n; ++ix) {
        const double x = grid.coord(ix) / radius;
        if (!(x * x + y * y < 1.0)) continue;  // strict, as zernike_value
        double v = 0, xa = 1;
        for (int a = 0; a <= n; ++a, xa *= x) {
          double yb = 1;
          for (int b = 0; a + b <= n; ++b, yb *= y) v += c[a * (n + 1) + b] * xa * yb;
        }
        modes[k][iy * grid.n + ix] = v;
      }
    }
  }
  return modes;
}

}  // namespace sapps

namespace sapps {
namespace {
struct Poly2 {
  int d;
  std::vector<double> c;  // c[a*(d+1)+b] · x^a y^b
  explicit Poly2(int degree) : d(degree), c(size_t(degree + 1) * (degree + 1), 0.0) {}
  double& at(int a, int b) { return c[a * (d + 1) + b]; }
  double at(int a, int b) const { return c[a * (d + 1) + b]; }
};
Poly2 multiply(const Poly2& p, const Poly2& q, int degree) {
  Poly2 r(degree);
  for (int a = 0; a <= p.d; ++a)
    for (int b = 0; b <= p.d; ++b)
      for (int e = 0; e <= q.d; ++e)
        for (int f = 0; f <= q.d; ++f)
          if (p.at(a, b) != 0 && q.at(e, f) != 0 && a + e <= degree && b + f <= degree) r.at(a + e, b + f) += p.at(a, b) * q.at(e, f);
  return r;
}
}  // namespace

std::vector<double> zernike_polynomial(int j, int degree) {
  const auto [n, m] = noll_to_nm(j);
  if (degree < n) throw InputError("zernike_polynomial: degree " + std::to_string(degree) + " < radial order " + std::to_string(n));
  const int am = std::abs(m);
  // (x + i y)^|m| = Σ_k C(|m|, k) x^(|m|-k) (i y)^k: real part for cos, imaginary part for sin.
  Poly2 angular(degree);
  for (int k = 0; k <= am; ++k) {
    const double binom = std::tgamma(am + 1) / (std::tgamma(k + 1) * std::tgamma(am - k + 1));
    const int ipow = k % 4;  // i^k: 1, i, -1, -i
    double re = 0, im = 0;
    if (ipow == 0) re = 1;
    if (ipow == 1) im = 1;
    if (ipow == 2) re = -1;
    if (ipow == 3) im = -1;
    angular.at(am - k, k) += binom * (m >= 0 ? re : im);
  }
  Poly2 r2(degree);  // x² + y²
  if (degree >= 2) {
    r2.at(2, 0) = 1;
    r2.at(0, 2) = 1;
  }
  Poly2 result(degree);
  for (int k = 0; k <= (n - am) / 2; ++k) {
    const double c = ((k % 2) ? -1.0 : 1.0) * std::tgamma(n - k + 1) /
                     (std::tgamma(k + 1) * std::tgamma((n + am) / 2 - k + 1) * std::tgamma((n - am) / 2 - k + 1));
    const int p = (n - 2 * k - am) / 2;  // power of (x² + y²)
    Poly2 term = angular;
    for (int i = 0; i < p; ++i) term = multiply(term, r2, degree);
    for (size_t i = 0; i < term.c.size(); ++i) result.c[i] += c * term.c[i];
  }
  const double norm = std::sqrt(n + 1.0) * (m == 0 ? 1.0 : std::sqrt(2.0));
  for (double& v : result.c) v *= norm;
  return result.c;
}
}  // namespace sapps
