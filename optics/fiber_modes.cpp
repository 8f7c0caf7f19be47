#include "optics/fiber_modes.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace sapps {
namespace {

double lp_equation(int l, double u, double v) {
  const double w = std::sqrt(v * v - u * u);
  return std::cyl_bessel_j(l, u) / (u * std::cyl_bessel_j(l + 1, u)) -
         std::cyl_bessel_k(l, w) / (w * std::cyl_bessel_k(l + 1, w));
}

// Bisection to the last representable double inside [lo, hi] where f changes sign from + to -.
double refine_root(int l, double lo, double hi, double v) {
  double flo = lp_equation(l, lo, v);
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;
    const double fm = lp_equation(l, mid, v);
    if (fm == 0) return mid;
    if ((fm > 0) == (flo > 0)) {
      lo = mid;
      flo = fm;
    } else {
      hi = mid;
    }
  }
  // Return the end with the smaller residual.
  return std::fabs(lp_equation(l, lo, v)) <= std::fabs(lp_equation(l, hi, v)) ? lo : hi;
}

void normalise(std::vector<double>& field, double pixel_area) {
  double s = 0;
  for (double v : field) s += v * v;
  const double k = 1.0 / std::sqrt(s * pixel_area);
  for (double& v : field) v *= k;
}

}  // namespace

double fiber_v_number(double core_radius, double numerical_aperture, double wavelength) {
  return 2 * M_PI / wavelength * core_radius * numerical_aperture;
}

std::vector<LpRoot> lp_mode_roots(double v) {
  std::vector<LpRoot> roots;
  const int samples = 501;
  for (int l = 0;; ++l) {
    int found = 0;
    double prev_u = 0, prev_f = 0;
    for (int k = 0; k < samples; ++k) {
      // θ from 0.499π towards 0, endpoint excluded: u increases towards V.
      const double theta = 0.499 * M_PI * (1.0 - double(k) / samples);
      const double u = v * std::cos(theta);
      const double f = lp_equation(l, u, v);
      if (k > 0 && prev_f > 0 && f < 0) {
        const double r = refine_root(l, prev_u, u, v);
        // A pole of J_l/(u J_{l+1}) also flips sign; a true root has a small residual of the
        // pole-free form J_l(u) w K_{l+1}(w) - K_l(w) u J_{l+1}(u).
        const double w = std::sqrt(v * v - r * r);
        const double g = std::cyl_bessel_j(l, r) * w * std::cyl_bessel_k(l + 1, w) -
                         std::cyl_bessel_k(l, w) * r * std::cyl_bessel_j(l + 1, r);
        const double scale = std::fabs(std::cyl_bessel_k(l, w) * r) + std::fabs(w * std::cyl_bessel_k(l + 1, w));
        if (std::fabs(g) <= 1e-8 * scale) {
          roots.push_back({l, r, w});
          ++found;
        }
      }
      prev_u = u;
      prev_f = f;
    }
    if (found == 0) break;
  }
  return roots;
}

std::vector<FiberMode> step_index_fiber_modes(const Grid& focal, double a, double na, double wavelength) {
  const double v = fiber_v_number(a, na, wavelength);
  const auto roots = lp_mode_roots(v);
  if (roots.empty()) throw InputError("step-index fibre guides no mode (V = " + std::to_string(v) + ")");
  std::vector<FiberMode> modes;
  for (const auto& root : roots) {
    const double beta = std::sqrt((v * v + root.w * root.w - root.u * root.u) / (2 * a * a));
    const double outer = std::cyl_bessel_j(root.l, root.u) / std::cyl_bessel_k(root.l, root.w);
    std::vector<double> radial(focal.size()), theta(focal.size());
    // The radial profile depends on r only: on a symmetric grid, evaluate it once per (|x|, |y|) pair.
    auto profile = [&](double r) {
      const double rho = r / a;
      return rho < 1 ? std::cyl_bessel_j(root.l, root.u * rho) : outer * std::cyl_bessel_k(root.l, root.w * rho);
    };
    const int n = focal.n;
    std::vector<double> cache(size_t(n) * n, NAN);
    for (int iy = 0; iy < n; ++iy)
      for (int ix = 0; ix < n; ++ix) {
        const double x = focal.coord(ix), y = focal.coord(iy);
        const int i = iy * n + ix;
        int kx = ix, ky = iy;
        if (focal.is_symmetric()) {
          kx = std::max(ix, n - 1 - ix);
          ky = std::max(iy, n - 1 - iy);
          if (kx < ky) std::swap(kx, ky);
        }
        double& r = cache[size_t(ky) * n + kx];
        if (std::isnan(r)) r = profile(std::hypot(x, y));
        radial[i] = r;
        theta[i] = std::atan2(y, x);
      }
    const int copies = root.l == 0 ? 1 : 2;
    for (int c = 0; c < copies; ++c) {
      FiberMode m;
      m.l = root.l;
      m.sine = (copies == 2 && c == 0);
      m.u = root.u;
      m.w = root.w;
      m.beta = beta;
      m.field.resize(focal.size());
      for (int i = 0; i < focal.size(); ++i)
        m.field[i] = radial[i] * (m.sine ? std::sin(-root.l * theta[i]) : std::cos(root.l * theta[i]));
      normalise(m.field, focal.pixel_area());
      modes.push_back(std::move(m));
    }
  }
  std::stable_sort(modes.begin(), modes.end(), [](const FiberMode& x, const FiberMode& y) { return x.beta > y.beta; });
  // Name by radial order within each l: LP_{l, k}.
  std::vector<int> radial_count(64, 0);
  for (size_t i = 0; i < modes.size(); ++i) {
    if (i > 0 && modes[i].l == modes[i - 1].l && modes[i].u == modes[i - 1].u) {
      modes[i].name = modes[i - 1].name;
      continue;
    }
    const int k = ++radial_count[std::min(modes[i].l, 63)];
    modes[i].name = "LP" + std::to_string(modes[i].l) + std::to_string(k);
  }
  return modes;
}

FiberMode gaussian_fiber_mode(const Grid& focal, double mode_field_radius) {
  if (!(mode_field_radius > 0)) throw InputError("Gaussian fibre mode: mode field radius must be > 0");
  FiberMode m;
  m.name = "LP01 (Gaussian)";
  m.field.resize(focal.size());
  for (int iy = 0; iy < focal.n; ++iy)
    for (int ix = 0; ix < focal.n; ++ix) {
      const double r2 = focal.coord(ix) * focal.coord(ix) + focal.coord(iy) * focal.coord(iy);
      m.field[iy * focal.n + ix] = std::exp(-r2 / (mode_field_radius * mode_field_radius));
    }
  normalise(m.field, focal.pixel_area());
  return m;
}

double matched_mode_field_radius(double diameter, double focal_length, double wavelength) {
  // Maximise η(β) = 2 [(1 − exp(−β²)) / β]²: dη/dβ = 0 ⇔ 2β² exp(−β²) = 1 − exp(−β²).
  double lo = 0.5, hi = 2.0;
  for (int it = 0; it < 200; ++it) {
    const double b = 0.5 * (lo + hi);
    const double g = 2 * b * b * std::exp(-b * b) - (1 - std::exp(-b * b));
    (g > 0 ? lo : hi) = b;
  }
  const double beta = 0.5 * (lo + hi);
  return beta * 2 * wavelength * focal_length / (M_PI * diameter);
}

std::vector<double> mode_gram_matrix(const std::vector<FiberMode>& modes, double pixel_area) {
  const size_t n = modes.size();
  std::vector<double> g(n * n);
  for (size_t j = 0; j < n; ++j)
    for (size_t k = 0; k < n; ++k) {
      double s = 0;
      for (size_t i = 0; i < modes[j].field.size(); ++i) s += modes[j].field[i] * modes[k].field[i];
      g[j * n + k] = s * pixel_area;
    }
  return g;
}

}  // namespace sapps
