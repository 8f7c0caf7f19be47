#include "optics/disk_harmonics.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>

#include "core/error.hpp"

namespace sapps {

namespace {

double jm(int m, double x) { return std::cyl_bessel_j(double(m), x); }

// J_m'(x) = (J_{m-1}(x) - J_{m+1}(x)) / 2, and J_0' = -J_1.
double jm_prime(int m, double x) {
  if (m == 0) return -jm(1, x);
  return 0.5 * (jm(m - 1, x) - jm(m + 1, x));
}

// Root of f in [a, b] with f(a) f(b) < 0: bisection until the bracket is tight, which is
// robust; a Bessel function is smooth enough that 60 halvings reach the double precision.
double refine_root(const std::function<double(double)>& f, double a, double b) {
  double fa = f(a);
  for (int it = 0; it < 200 && (b - a) > 1e-15 * std::max(1.0, std::abs(a)); ++it) {
    const double mid = 0.5 * (a + b);
    const double fm = f(mid);
    if (fm == 0) return mid;
    if ((fm < 0) == (fa < 0)) {
      a = mid;
      fa = fm;
    } else {
      b = mid;
    }
  }
  return 0.5 * (a + b);
}

// n-th sign change of f on (start, ∞). Zeros of J_m and J_m' are spaced by about π (never less
// than ~2.4 for the first ones), so a 0.05 scan step cannot step over a pair of zeros.
double nth_zero(const std::function<double(double)>& f, double start, int n) {
  const double step = 0.05;
  double a = start, fa = f(a);
  int found = 0;
  for (int it = 0; it < 10000000; ++it) {
    double b = a + step, fb = f(b);
    if (fb == 0) {  // a scan point hit a zero exactly: count it and step off it
      if (++found == n) return b;
      b = std::nextafter(b, 2 * b);
      fb = f(b);
    } else if ((fa < 0) != (fb < 0)) {
      if (++found == n) return refine_root(f, a, b);
    }
    a = b;
    fa = fb;
  }
  throw InputError("bessel zero: not found (n = " + std::to_string(n) + ")");
}

void check_mn(int m, int n, const char* who) {
  if (m < 0 || n < 1)
    throw InputError(std::string(who) + ": need m >= 0 and n >= 1, got m = " + std::to_string(m) +
                     ", n = " + std::to_string(n));
}

}  // namespace

// Scans start at x = m (m = 0: just above 0): the first zero of J_m and of J_m' (m >= 1) lies
// beyond m, and starting there keeps J_m(x) ~ x^m from underflowing to an exact 0 for large m.
double bessel_j_zero(int m, int n) {
  check_mn(m, n, "bessel_j_zero");
  return nth_zero([m](double x) { return jm(m, x); }, m == 0 ? 1e-3 : double(m), n);
}

double bessel_jp_zero(int m, int n) {
  check_mn(m, n, "bessel_jp_zero");
  // For m = 0, J_0'(x) = -J_1(x) vanishes at x = 0; starting at 1e-3 skips that trivial zero.
  return nth_zero([m](double x) { return jm_prime(m, x); }, m == 0 ? 1e-3 : double(m), n);
}

std::vector<DiskHarmonicOrder> disk_harmonic_orders(int num_modes, DiskBoundary bc) {
  if (num_modes < 1)
    throw InputError("disk_harmonic_orders: num_modes must be >= 1, got " +
                     std::to_string(num_modes));
  auto zero = [bc](int n, int m) {
    return bc == DiskBoundary::dirichlet ? bessel_j_zero(m, n) : bessel_jp_zero(m, n);
  };
  struct Cand { int n, m; double lambda; };
  std::vector<Cand> cands{{1, 0, zero(1, 0)}};
  std::vector<DiskHarmonicOrder> out;
  auto seen = [&](int n, int m) {
    for (const auto& c : cands) if (c.n == n && c.m == m) return true;
    for (const auto& o : out) if (o.n == n && o.m == m) return true;
    return false;
  };
  while (int(out.size()) < num_modes) {
    // np.argmin: the first smallest energy λ² (equivalently the smallest λ > 0).
    size_t k = 0;
    for (size_t i = 1; i < cands.size(); ++i)
      if (cands[i].lambda < cands[k].lambda) k = i;
    const Cand c = cands[k];
    cands.erase(cands.begin() + long(k));
    if (c.m != 0) out.push_back({c.n, -c.m, c.lambda});
    out.push_back({c.n, c.m, c.lambda});
    if (!seen(c.n, c.m + 1)) cands.push_back({c.n, c.m + 1, zero(c.n, c.m + 1)});
    if (!seen(c.n + 1, c.m)) cands.push_back({c.n + 1, c.m, zero(c.n + 1, c.m)});
  }
  out.resize(size_t(num_modes));
  return out;
}

double disk_harmonic_value(const DiskHarmonicOrder& o, double x, double y, double diameter) {
  const double r = std::sqrt(x * x + y * y);
  if (r > 0.5 * diameter) return 0.0;
  const int am = std::abs(o.m);
  const double radial = jm(am, o.lambda * (2.0 * r / diameter));
  if (o.m == 0) return radial;
  const double theta = std::atan2(y, x);
  return radial * (o.m > 0 ? std::cos(am * theta) : std::sin(am * theta));
}

std::vector<std::vector<double>> disk_harmonic_basis(const Grid& grid, int num_modes,
                                                     double diameter, DiskBoundary bc,
                                                     DiskHarmonicNorm norm) {
  if (!(diameter > 0)) throw InputError("disk_harmonic_basis: diameter must be > 0");
  const auto orders = disk_harmonic_orders(num_modes, bc);
  const int n = grid.n;
  const double r2 = 0.25 * diameter * diameter;
  std::vector<std::vector<double>> modes;
  modes.reserve(orders.size());
  for (const auto& o : orders) {
    std::vector<double> z(grid.size(), 0.0);
    double sum_sq = 0;
    long count = 0;
    for (int iy = 0; iy < n; ++iy) {
      const double y = grid.coord(iy);
      for (int ix = 0; ix < n; ++ix) {
        const double x = grid.coord(ix);
        if (x * x + y * y > r2) continue;  // mask exactly as circular_aperture
        const double v = disk_harmonic_value(o, x, y, diameter);
        z[iy * n + ix] = v;
        sum_sq += v * v;
        ++count;
      }
    }
    if (count == 0 || !(sum_sq > 0))
      throw InputError("disk_harmonic_basis: the disk covers no pixel of the grid");
    double denom = 1;
    switch (norm) {
      case DiskHarmonicNorm::unit_rms: denom = std::sqrt(sum_sq / double(count)); break;
      case DiskHarmonicNorm::unit_energy: denom = std::sqrt(sum_sq * grid.pixel_area()); break;
      case DiskHarmonicNorm::unit_sum_squares: denom = std::sqrt(sum_sq); break;
    }
    for (double& v : z) v /= denom;
    modes.push_back(std::move(z));
  }
  return modes;
}

}  // namespace sapps
