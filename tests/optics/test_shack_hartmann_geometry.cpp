// Shack–Hartmann sensor: geometry, optics against an independent brute-force model, tilt response,
// linearity, the packed and float paths, input checks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <thread>
#include <vector>

#include "core/error.hpp"
#include "optics/aperture.hpp"
#include "optics/shack_hartmann.hpp"
#include "optics/zernike.hpp"

namespace sapps {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Rig {
  Grid grid;
  std::vector<double> aperture;
  ShackHartmannSensor sensor;
  Rig(int n, int lenslets, ShackHartmannParams p = {})
      : grid(Grid::symmetric(n, 0.5)), aperture(circular_aperture(grid, 0.5)), sensor(grid, aperture, with_lenslets(p, lenslets)) {}
  static ShackHartmannParams with_lenslets(ShackHartmannParams p, int l) {
    p.lenslets = l;
    return p;
  }
};

const Rig& thesis() {
  static const Rig s(240, 12);
  return s;
}

// A rough aberration: Zernike 2..10 of about 1 rad each plus ±0.3 rad of pixel noise.
std::vector<double> random_phase(const Grid& g, uint64_t seed) {
  Rng rng(seed);
  const auto modes = zernike_basis(g, 9, 0.5, 2);
  std::vector<double> phase(g.size(), 0.0);
  for (const auto& m : modes) {
    const double c = rng.uniform(-1, 1);
    for (int i = 0; i < g.size(); ++i) phase[i] += c * m[i];
  }
  for (double& p : phase) p += rng.uniform(-0.3, 0.3);
  return phase;
}

// Independent model, in physical units and by the direct double sum (no separability, no fold):
// E = ap·sqrt(P/(Σap²δ²))·e^{iφ}, magnified E_m = E/mag on pixels δ_m; for each camera pixel u of
// the cell, F(u) = δ_m²/(iλf)·Σ_{x in cell} E_m(x)·exp(−2πi (u−c)·(x−c)/(λf)); power |F|²·δ_m².
struct Brute {
  std::vector<double> image;   // photons per pixel on the full grid (lenslets with pixels)
  std::vector<double> slopes;  // centroids of the valid lenslets (x then y), metres, minus nothing
};
Brute brute_force(const ShackHartmannSensor& sh, const std::vector<double>& aperture, const std::vector<double>& phase, double photons) {
  const Grid& g = sh.pupil_grid();
  const ShackHartmannParams& p = sh.params();
  const double mag = p.magnification, lf = p.wavelength * sh.focal_length(), dm = g.delta * mag;
  double power = 0;
  for (double a : aperture) power += a * a * g.delta * g.delta;
  const double norm = std::sqrt(photons / power) / mag;
  Brute out;
  out.image.assign(g.size(), 0.0);
  std::vector<double> cen(sh.lenslets().size() * 2);
  std::vector<std::complex<double>> field(g.size());
  for (int i = 0; i < g.size(); ++i) field[i] = aperture[i] * norm * std::polar(1.0, phase[i]);
  for (std::size_t li = 0; li < sh.lenslets().size(); ++li) {
    const auto& l = sh.lenslets()[li];
    const int wx = l.x1 - l.x0, wy = l.y1 - l.y0;
    // exp(−2πi (u−c)(x−c)/(λf)) = ex[u][x]·ey[v][y], tabulated to keep the direct sum affordable.
    std::vector<std::complex<double>> ex(wx * wx), ey(wy * wy);
    for (int u = 0; u < wx; ++u)
      for (int x = 0; x < wx; ++x)
        ex[u * wx + x] = std::polar(1.0, -2 * kPi * (g.coord(l.x0 + u) * mag - l.cx) * (g.coord(l.x0 + x) * mag - l.cx) / lf);
    for (int v = 0; v < wy; ++v)
      for (int y = 0; y < wy; ++y)
        ey[v * wy + y] = std::polar(1.0, -2 * kPi * (g.coord(l.y0 + v) * mag - l.cy) * (g.coord(l.y0 + y) * mag - l.cy) / lf);
    double n = 0, sx = 0, sy = 0;
    for (int v = 0; v < wy; ++v)
      for (int u = 0; u < wx; ++u) {
        std::complex<double> f = 0;
        for (int y = 0; y < wy; ++y)
          for (int x = 0; x < wx; ++x) f += field[(l.y0 + y) * g.n + l.x0 + x] * ex[u * wx + x] * ey[v * wy + y];
        f *= dm * dm / lf;
        const double I = std::norm(f) * dm * dm;
        const double xu = g.coord(l.x0 + u) * mag - l.cx, yv = g.coord(l.y0 + v) * mag - l.cy;
        out.image[(l.y0 + v) * g.n + l.x0 + u] = I;
        n += I + 1e-10, sx += (I + 1e-10) * xu, sy += (I + 1e-10) * yv;
      }
    cen[2 * li] = sx / n, cen[2 * li + 1] = sy / n;
  }
  const int nv = sh.num_valid();
  out.slopes.resize(2 * nv);
  for (int k = 0; k < nv; ++k) {
    out.slopes[k] = cen[2 * sh.valid_lenslets()[k]];
    out.slopes[nv + k] = cen[2 * sh.valid_lenslets()[k] + 1];
  }
  return out;
}

TEST(ShackHartmannGeometry, ThesisCountsAndScales) {
  const auto& sh = thesis().sensor;
  EXPECT_NEAR(sh.camera_pixel(), 0.5 / 240 * 0.01, 1e-18);
  EXPECT_NEAR(sh.pitch(), 5e-3 / 12, 1e-15);
  EXPECT_NEAR(sh.focal_length(), 50 * 5e-3 / 12, 1e-15);
  EXPECT_NEAR(sh.photon_flux(), 3.9e12, 1e-3);
  ASSERT_EQ(sh.lenslets().size(), 169u);
  int full = 0, half = 0, quarter = 0;
  for (const auto& l : sh.lenslets()) {
    const int w = l.x1 - l.x0, h = l.y1 - l.y0;
    if (w == 20 && h == 20) ++full;
    else if ((w == 20 && h == 10) || (w == 10 && h == 20)) ++half;
    else if (w == 10 && h == 10) ++quarter;
    // Centres at integer multiples of the pitch, the cell centred on it (or cut by the grid edge).
    EXPECT_NEAR(std::remainder(l.cx / sh.pitch(), 1.0), 0.0, 1e-12);
    if (w == 20) {
      EXPECT_NEAR((l.x0 + l.x1 - 1) / 2.0 - 119.5, l.cx / sh.camera_pixel(), 1e-9);
    }
  }
  EXPECT_EQ(full, 121);
  EXPECT_EQ(half, 44);
  EXPECT_EQ(quarter, 4);
  EXPECT_EQ(sh.num_valid(), 109);
  EXPECT_EQ(sh.num_slopes(), 218);
  // Valid = flux > half the largest; the cells tile the grid.
  double fmax = 0;
  int pixels = 0;
  for (const auto& l : sh.lenslets()) fmax = std::max(fmax, l.reference_flux), pixels += (l.x1 - l.x0) * (l.y1 - l.y0);
  EXPECT_EQ(pixels, 240 * 240);
  for (const auto& l : sh.lenslets()) EXPECT_EQ(l.valid, l.reference_flux > 0.5 * fmax);
  // Valid lenslets keep the reference order (rows of cells, x fastest).
  EXPECT_TRUE(std::is_sorted(sh.valid_lenslets().begin(), sh.valid_lenslets().end()));
}

TEST(ShackHartmannGeometry, OtherGridsTileTheGrid) {
  for (auto [n, nl] : {std::pair{128, 12}, std::pair{128, 40}, std::pair{240, 40}}) {
    const Rig s(n, nl);
    int pixels = 0;
    for (const auto& l : s.sensor.lenslets()) {
      pixels += (l.x1 - l.x0) * (l.y1 - l.y0);
      // Every pixel of the cell is nearer to this centre than half a pitch.
      EXPECT_LE(std::abs(s.grid.coord(l.x0) * 0.01 - l.cx), s.sensor.pitch() / 2);
      EXPECT_LE(std::abs(s.grid.coord(l.x1 - 1) * 0.01 - l.cx), s.sensor.pitch() / 2);
    }
    EXPECT_EQ(pixels, n * n) << n << "/" << nl;
    EXPECT_GT(s.sensor.num_valid(), 0);
  }
  EXPECT_EQ(Rig(128, 12).sensor.lenslets().size(), 169u);
}

TEST(ShackHartmannOptics, FlatWavefrontGivesZeroSlopes) {
  const auto& sh = thesis().sensor;
  std::vector<double> flat(sh.pupil_grid().size(), 0.0), piston(sh.pupil_grid().size(), 1.3);
  std::vector<float> flat_f(flat.size(), 0.0f);
  std::vector<double> s(sh.num_slopes(), 1.0);
  // The reference frame holds 1 photon: the same frame gives exactly zero, in both precisions.
  sh.measure_photons(flat.data(), nullptr, s.data(), 1.0);
  for (double v : s) EXPECT_EQ(v, 0.0);
  sh.measure_photons(flat_f.data(), nullptr, s.data(), 1.0);
  for (double v : s) EXPECT_EQ(v, 0.0);
  // A loop frame (3.9e8 photons) differs only through the 1e-10 floor added to every pixel.
  sh.measure(flat.data(), nullptr, s.data(), 1e-4);
  for (double v : s) EXPECT_NEAR(v, 0.0, 1e-12 * sh.camera_pixel());
  sh.measure(flat_f.data(), nullptr, s.data(), 1e-4);
  for (double v : s) EXPECT_NEAR(v, 0.0, 1e-12 * sh.camera_pixel());
  sh.measure_photons(piston.data(), nullptr, s.data(), 1.0);  // a constant phase changes no intensity
  for (double v : s) EXPECT_NEAR(v, 0.0, 1e-12 * sh.camera_pixel());
}

TEST(ShackHartmannOptics, MatchesBruteForceSpotsAndCentroids) {
  // The thesis grid (symmetric cells, folded kernels) and 128²/12 (asymmetric cells, general kernels).
  for (int n : {240, 128}) {
    const Rig local(n, 12);
    const Rig& s = n == 240 ? thesis() : local;
    const auto& sh = s.sensor;
    const auto phase = random_phase(s.grid, 7);
    const double photons = 3.9e8;
    const Brute ref = brute_force(sh, s.aperture, phase, photons);
    const Brute flat = brute_force(sh, s.aperture, std::vector<double>(phase.size(), 0.0), 1.0);

    const auto image = sh.camera_image(phase.data(), photons);
    const double imax = *std::max_element(ref.image.begin(), ref.image.end());
    for (int i = 0; i < s.grid.size(); ++i) ASSERT_NEAR(image[i], ref.image[i], 1e-11 * imax) << "pixel " << i;

    // Slopes: brute centroids minus the brute reference (flat frame of 1 photon).
    std::vector<double> sd(sh.num_slopes()), sf(sh.num_slopes());
    std::vector<float> phase_f(phase.begin(), phase.end());
    sh.measure_photons(phase.data(), nullptr, sd.data(), photons);
    sh.measure_photons(phase_f.data(), nullptr, sf.data(), photons);
    const double px = sh.camera_pixel();
    double largest = 0;
    for (int k = 0; k < sh.num_slopes(); ++k) {
      const double want = ref.slopes[k] - flat.slopes[k];
      largest = std::max(largest, std::abs(want));
      EXPECT_NEAR(sd[k], want, 1e-9 * px) << "slope " << k << " n " << n;
      EXPECT_NEAR(sf[k], want, 2e-5 * px) << "float slope " << k << " n " << n;
    }
    EXPECT_GT(largest, 0.3 * px);  // the aberration is not negligible
    for (int k = 0; k < sh.num_slopes(); ++k) EXPECT_NEAR(sh.reference_slopes()[k], flat.slopes[k], 1e-9 * px);
  }
}

TEST(ShackHartmannOptics, ExactlyNyquistCellsConservePower) {
  // With 15 lenslets on 240² every cell is a full 16×16 square; with F = δ_cam/λ each camera
  // cell spans exactly one period of its discrete Fourier transform, so by Parseval the frame
  // holds all the light: a check of the absolute intensity scale.
  ShackHartmannParams p;
  p.f_number = (0.5 / 240 * 0.01) / p.wavelength;
  const Rig s(240, 15, p);
  for (const auto& l : s.sensor.lenslets()) ASSERT_EQ((l.x1 - l.x0) * (l.y1 - l.y0), 256);
  const auto phase = random_phase(s.grid, 3);
  const auto image = s.sensor.camera_image(phase.data(), 2.5);
  double total = 0;
  for (double v : image) total += v;
  EXPECT_NEAR(total, 2.5, 1e-11);
}

TEST(ShackHartmannOptics, TiltShiftsEverySpotByFocalLengthTimesAngle) {
  const auto& s = thesis();
  const auto& sh = s.sensor;
  const double mag = sh.params().magnification, k = 2 * kPi / sh.params().wavelength;
  const double shift = 0.25 * sh.camera_pixel();      // wanted spot displacement
  const double angle = shift / sh.focal_length();     // tilt behind the magnifier
  std::vector<double> phase(s.grid.size());
  for (int iy = 0; iy < s.grid.n; ++iy)
    for (int ix = 0; ix < s.grid.n; ++ix) phase[iy * s.grid.n + ix] = k * angle * mag * s.grid.coord(ix);  // pupil angle = angle·mag
  std::vector<double> sl(sh.num_slopes());
  sh.measure(phase.data(), nullptr, sl.data(), 1e-4);
  const int nv = sh.num_valid();
  for (int i = 0; i < nv; ++i) {
    const auto& l = sh.lenslets()[sh.valid_lenslets()[i]];
    int lit = 0;  // aperture pixels in the cell
    for (int y = l.y0; y < l.y1; ++y)
      for (int x = l.x0; x < l.x1; ++x) lit += s.aperture[y * s.grid.n + x] > 0;
    const bool filled = lit == (l.x1 - l.x0) * (l.y1 - l.y0);
    // The finite cell cuts the spot's sinc² wings, which lowers the centroid gain to about
    // 1 − 2W·I(W)/∫I ≈ 0.97 for a 20-px cell and a 3.6-px spot; partly lit cells lose a bit more.
    EXPECT_GT(sl[i], (filled ? 0.955 : 0.92) * shift) << "lenslet " << i;
    EXPECT_LT(sl[i], (filled ? 0.975 : 1.0) * shift) << "lenslet " << i;
    EXPECT_LT(std::abs(sl[nv + i]), (filled ? 1e-9 : 0.03) * shift) << "lenslet " << i;
  }
  // The same tilt along y moves the y slopes of the transposed lenslets identically.
  std::vector<double> phase_y(s.grid.size()), sy(sh.num_slopes());
  for (int iy = 0; iy < s.grid.n; ++iy)
    for (int ix = 0; ix < s.grid.n; ++ix) phase_y[iy * s.grid.n + ix] = phase[ix * s.grid.n + iy];
  sh.measure(phase_y.data(), nullptr, sy.data(), 1e-4);
  for (int i = 0; i < nv; ++i) {
    const auto& l = sh.lenslets()[sh.valid_lenslets()[i]];
    int t = -1;  // the lenslet at the transposed position
    for (int j = 0; j < nv; ++j) {
      const auto& m = sh.lenslets()[sh.valid_lenslets()[j]];
      if (m.x0 == l.y0 && m.y0 == l.x0) t = j;
    }
    ASSERT_GE(t, 0);
    EXPECT_NEAR(sy[nv + t], sl[i], 1e-12 * shift);
  }
}

TEST(ShackHartmannOptics, SlopesAreLinearForSmallZernikes) {
  const auto& s = thesis();
  const auto& sh = s.sensor;
  const auto modes = zernike_basis(s.grid, 9, 0.5, 2);
  std::vector<double> phase(s.grid.size()), s1(sh.num_slopes()), s2(sh.num_slopes()), sm(sh.num_slopes());
  const double eps = 0.05;  // rad rms
  for (const auto& m : modes) {
    for (int i = 0; i < s.grid.size(); ++i) phase[i] = eps * m[i];
    sh.measure(phase.data(), nullptr, s1.data(), 1e-4);
    for (int i = 0; i < s.grid.size(); ++i) phase[i] = 2 * eps * m[i];
    sh.measure(phase.data(), nullptr, s2.data(), 1e-4);
    for (int i = 0; i < s.grid.size(); ++i) phase[i] = -eps * m[i];
    sh.measure(phase.data(), nullptr, sm.data(), 1e-4);
    double norm = 0, dev2 = 0, devm = 0;
    for (int k = 0; k < sh.num_slopes(); ++k) {
      norm += 4 * s1[k] * s1[k];
      dev2 += (s2[k] - 2 * s1[k]) * (s2[k] - 2 * s1[k]);
      devm += (sm[k] + s1[k]) * (sm[k] + s1[k]);
    }
    EXPECT_GT(std::sqrt(norm), 1e-3 * sh.camera_pixel());
    EXPECT_LT(std::sqrt(dev2), 0.01 * std::sqrt(norm));
    EXPECT_LT(std::sqrt(devm), 0.01 * std::sqrt(norm));
  }
}

TEST(ShackHartmannOptics, PackedAndFullGridPathsAgreeExactly) {
  const auto& s = thesis();
  const auto& sh = s.sensor;
  const auto phase = random_phase(s.grid, 11);
  std::vector<float> phase_f(phase.begin(), phase.end());
  std::vector<double> packed_d(sh.packed_size());
  std::vector<float> packed_f(sh.packed_size());
  sh.pack(phase.data(), packed_d.data());
  sh.pack(phase.data(), packed_f.data());
  for (int i = 0; i < sh.packed_size(); ++i) ASSERT_EQ(packed_d[i], phase[sh.packed_pixels()[i]]);
  std::vector<double> a(sh.num_slopes()), b(sh.num_slopes());
  sh.measure(phase.data(), nullptr, a.data(), 1e-4);
  sh.measure_packed(packed_d.data(), nullptr, b.data(), sh.photon_flux() * 1e-4);
  EXPECT_EQ(a, b);
  sh.measure(phase_f.data(), nullptr, a.data(), 1e-4);
  sh.measure_packed(packed_f.data(), nullptr, b.data(), sh.photon_flux() * 1e-4);
  EXPECT_EQ(a, b);
}

TEST(ShackHartmannOptics, ConcurrentMeasurementsMatchSerial) {
  const auto& s = thesis();
  const auto& sh = s.sensor;
  const auto p1 = random_phase(s.grid, 21), p2 = random_phase(s.grid, 22);
  std::vector<double> w1(sh.num_slopes()), w2(sh.num_slopes());
  sh.measure(p1.data(), nullptr, w1.data(), 1e-4);
  sh.measure(p2.data(), nullptr, w2.data(), 1e-4);
  bool same1 = true, same2 = true;
  auto work = [&](const std::vector<double>& p, const std::vector<double>& want, bool& same) {
    std::vector<double> got(sh.num_slopes());
    for (int r = 0; r < 50; ++r) {
      sh.measure(p.data(), nullptr, got.data(), 1e-4);
      same = same && got == want;
    }
  };
  std::thread t1(work, std::cref(p1), std::cref(w1), std::ref(same1));
  std::thread t2(work, std::cref(p2), std::cref(w2), std::ref(same2));
  t1.join(), t2.join();
  EXPECT_TRUE(same1);
  EXPECT_TRUE(same2);
}

TEST(ShackHartmannInput, BadArgumentsThrow) {
  const Grid g = Grid::symmetric(64, 0.5);
  const auto ap = circular_aperture(g, 0.5);
  EXPECT_THROW(ShackHartmannSensor(g, std::vector<double>(10, 1.0)), InputError);
  EXPECT_THROW(ShackHartmannSensor(g, std::vector<double>(g.size(), 0.0)), InputError);
  ShackHartmannParams p;
  p.lenslets = 0;
  EXPECT_THROW(ShackHartmannSensor(g, ap, p), ConfigError);
  p = {};
  p.f_number = -1;
  EXPECT_THROW(ShackHartmannSensor(g, ap, p), ConfigError);
  p = {};
  p.wavelength = 0;
  EXPECT_THROW(ShackHartmannSensor(g, ap, p), ConfigError);
  const ShackHartmannSensor sh(g, ap);
  std::vector<double> phase(g.size(), 0.0), s(sh.num_slopes());
  EXPECT_THROW(sh.measure_photons(phase.data(), nullptr, s.data(), -1.0), InputError);
  EXPECT_THROW(sh.measure(phase.data(), nullptr, s.data(), std::nan("")), InputError);
}

}  // namespace
}  // namespace sapps
