// Photon noise of the Shack–Hartmann slopes: unbiased, with the delta-method covariance of a
// Poisson frame, in both the joint-Gaussian and the per-pixel Poisson regime; deterministic.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "optics/aperture.hpp"
#include "optics/shack_hartmann.hpp"
#include "optics/zernike.hpp"

namespace sapps {
namespace {

// Zernike 2..10 of about 1 rad; inside every cell the two triangles on either side of the
// diagonal are tilted apart, splitting the spot into two spots ±(4, 4) px from its centre along
// the diagonal, so that the x and y centroid noises are strongly correlated.
std::vector<double> aberration(const ShackHartmannSensor& sh) {
  const Grid& g = sh.pupil_grid();
  Rng rng(99);
  const auto modes = zernike_basis(g, 9, 0.5, 2);
  std::vector<double> phase(g.size(), 0.0);
  for (const auto& m : modes) {
    const double c = rng.uniform(-1, 1);
    for (int i = 0; i < g.size(); ++i) phase[i] += c * m[i];
  }
  const double mag = sh.params().magnification, px = sh.camera_pixel();
  const double kappa = 2 * 3.14159265358979 * 4 * px * px / (sh.params().wavelength * sh.focal_length());  // 4 px per px offset
  for (const auto& l : sh.lenslets())
    for (int y = l.y0; y < l.y1; ++y)
      for (int x = l.x0; x < l.x1; ++x) {
        const double a = (g.coord(x) * mag - l.cx) / px, b = (g.coord(y) * mag - l.cy) / px;
        phase[y * g.n + x] += kappa * (a + b) * (a > b ? 1 : -1);
      }
  return phase;
}

// Per valid lenslet, the centroid's noise for Poisson pixels of mean λ (delta method on X/N):
// Var(x̂) = Σλ(x − x̄)²/N², Cov(x̂, ŷ) = Σλ(x − x̄)(y − ȳ)/N². Metres.
struct Theory {
  std::vector<double> sx, sy, cxy;
};
Theory theory(const ShackHartmannSensor& sh, const std::vector<double>& phase, double photons) {
  const auto image = sh.camera_image(phase.data(), photons);
  const Grid& g = sh.pupil_grid();
  const double mag = sh.params().magnification;
  Theory t;
  for (int li : sh.valid_lenslets()) {
    const auto& l = sh.lenslets()[li];
    double n = 0, mx = 0, my = 0;
    for (int y = l.y0; y < l.y1; ++y)
      for (int x = l.x0; x < l.x1; ++x) {
        const double lam = image[y * g.n + x];
        n += lam, mx += lam * g.coord(x) * mag, my += lam * g.coord(y) * mag;
      }
    mx /= n, my /= n;
    double vxx = 0, vyy = 0, vxy = 0;
    for (int y = l.y0; y < l.y1; ++y)
      for (int x = l.x0; x < l.x1; ++x) {
        const double lam = image[y * g.n + x], dx = g.coord(x) * mag - mx, dy = g.coord(y) * mag - my;
        vxx += lam * dx * dx, vyy += lam * dy * dy, vxy += lam * dx * dy;
      }
    t.sx.push_back(std::sqrt(vxx) / n), t.sy.push_back(std::sqrt(vyy) / n), t.cxy.push_back(vxy / (n * n));
  }
  return t;
}

// Draws `frames` noisy frames and checks the sample mean against the noiseless slopes, the
// sample standard deviations and x–y covariances against the theory.
void check_statistics(const ShackHartmannSensor& sh, const std::vector<double>& phase, double photons, int frames, uint64_t seed,
                      double* mean_var_ratio) {
  const int nv = sh.num_valid(), ns = sh.num_slopes();
  std::vector<double> clean(ns), s(ns), sum(ns, 0.0), sum2(ns, 0.0), sumxy(nv, 0.0);
  sh.measure_photons(phase.data(), nullptr, clean.data(), photons);
  Rng rng(seed);
  for (int f = 0; f < frames; ++f) {
    sh.measure_photons(phase.data(), &rng, s.data(), photons);
    for (int k = 0; k < ns; ++k) {
      const double d = s[k] - clean[k];
      sum[k] += d, sum2[k] += d * d;
    }
    for (int i = 0; i < nv; ++i) sumxy[i] += (s[i] - clean[i]) * (s[nv + i] - clean[nv + i]);
  }
  const Theory t = theory(sh, phase, photons);
  double ratio = 0;
  for (int k = 0; k < ns; ++k) {
    const double sigma = k < nv ? t.sx[k] : t.sy[k - nv];
    const double mean = sum[k] / frames, var = sum2[k] / frames - mean * mean;
    EXPECT_LT(std::abs(mean), 5 * sigma / std::sqrt(frames)) << "slope " << k;
    EXPECT_GT(std::sqrt(var), 0.8 * sigma) << "slope " << k;
    EXPECT_LT(std::sqrt(var), 1.25 * sigma) << "slope " << k;
    ratio += var / (sigma * sigma) / ns;
  }
  int correlated = 0;
  for (int i = 0; i < nv; ++i) {
    const double cov = sumxy[i] / frames - (sum[i] / frames) * (sum[nv + i] / frames);
    EXPECT_NEAR(cov, t.cxy[i], 5 * t.sx[i] * t.sy[i] / std::sqrt(frames)) << "lenslet " << i;
    correlated += std::abs(t.cxy[i]) > 0.5 * t.sx[i] * t.sy[i];
  }
  EXPECT_GT(correlated, nv / 2);  // the check above has teeth
  *mean_var_ratio = ratio;
}

struct Thesis {
  Grid grid = Grid::symmetric(240, 0.5);
  std::vector<double> aperture = circular_aperture(grid, 0.5);
};

TEST(ShackHartmannNoise, JointGaussianSumsAtLoopFlux) {
  const Thesis t;
  const ShackHartmannSensor sh(t.grid, t.aperture);
  const auto phase = aberration(sh);
  double ratio = 0;
  check_statistics(sh, phase, sh.photon_flux() * 1e-4, 400, 1, &ratio);  // ≈ 3.6e6 photons per lenslet
  EXPECT_NEAR(ratio, 1.0, 0.03);
}

TEST(ShackHartmannNoise, PerPixelPoissonAtLowFlux) {
  const Thesis t;
  ShackHartmannParams p;
  p.gaussian_threshold = 1e4;
  const ShackHartmannSensor sh(t.grid, t.aperture, p);
  const auto phase = aberration(sh);
  // ≈ 3000 photons per lenslet: below the threshold, so every pixel is a Poisson draw.
  double ratio = 0;
  check_statistics(sh, phase, 3.6e5, 300, 2, &ratio);
  EXPECT_NEAR(ratio, 1.0, 0.035);
  // The joint-Gaussian law at the same flux has the same statistics.
  p.gaussian_threshold = 0;
  const ShackHartmannSensor shg(t.grid, t.aperture, p);
  check_statistics(shg, phase, 3.6e5, 300, 3, &ratio);
  EXPECT_NEAR(ratio, 1.0, 0.035);
}

TEST(ShackHartmannNoise, StdShrinksWithFlux) {
  const Thesis t;
  const ShackHartmannSensor sh(t.grid, t.aperture);
  const auto phase = aberration(sh);
  const int ns = sh.num_slopes(), frames = 200;
  double rms[2];
  for (int c = 0; c < 2; ++c) {
    const double photons = c == 0 ? 1e7 : 1e9;
    std::vector<double> clean(ns), s(ns);
    sh.measure_photons(phase.data(), nullptr, clean.data(), photons);
    Rng rng(7);
    double sum2 = 0;
    for (int f = 0; f < frames; ++f) {
      sh.measure_photons(phase.data(), &rng, s.data(), photons);
      for (int k = 0; k < ns; ++k) sum2 += (s[k] - clean[k]) * (s[k] - clean[k]);
    }
    rms[c] = std::sqrt(sum2 / (frames * ns));
  }
  EXPECT_NEAR(rms[0] / rms[1], 10.0, 0.5);  // 100× the photons: 10× less noise
}

TEST(ShackHartmannNoise, DeterministicPerSeedAndSwitchable) {
  const Thesis t;
  const ShackHartmannSensor sh(t.grid, t.aperture);
  const auto phase = aberration(sh);
  std::vector<float> phase_f(phase.begin(), phase.end());
  const int ns = sh.num_slopes();
  std::vector<double> a(ns), b(ns), c(ns), clean(ns);
  for (int low = 0; low < 2; ++low) {  // the Gaussian and the per-pixel regime
    const double photons = low ? 1e5 : 3.9e8;
    Rng r1(42, 3), r2(42, 3), r3(43, 3);
    for (int f = 0; f < 3; ++f) {
      sh.measure_photons(phase.data(), &r1, a.data(), photons);
      sh.measure_photons(phase.data(), &r2, b.data(), photons);
      sh.measure_photons(phase.data(), &r3, c.data(), photons);
      EXPECT_EQ(a, b);
      EXPECT_NE(a, c);
      sh.measure_photons(phase_f.data(), &r1, a.data(), photons);
      sh.measure_photons(phase_f.data(), &r2, b.data(), photons);
      EXPECT_EQ(a, b);
    }
  }
  // photon_noise = false: the Rng is ignored (and left untouched).
  ShackHartmannParams p;
  p.photon_noise = false;
  const ShackHartmannSensor quiet(t.grid, t.aperture, p);
  Rng r(5), fresh(5);
  quiet.measure(phase.data(), &r, a.data(), 1e-4);
  quiet.measure(phase.data(), nullptr, clean.data(), 1e-4);
  EXPECT_EQ(a, clean);
  EXPECT_EQ(r.next_u64(), fresh.next_u64());
}

}  // namespace
}  // namespace sapps
