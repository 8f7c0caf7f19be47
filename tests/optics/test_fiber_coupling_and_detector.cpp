// The optical elements at the end of the AO chain, on their own: the fibre's guided power from mode
// overlaps, the photodetector's binning and noise, the edge-band tilt measure and the Strehl meter.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numeric>

#include "optics/aperture.hpp"
#include "optics/fiber_coupling.hpp"
#include "optics/grid.hpp"
#include "optics/photodetector.hpp"
#include "optics/strehl_meter.hpp"
#include "optics/tilt_measure.hpp"

namespace sapps {
namespace {

TEST(FiberCoupling, OneGaussianModeGuidesItsGramTimesTheOverlapSquared) {
  const Grid g = Grid::symmetric(64, 40e-6);
  const std::vector<FiberMode> modes{gaussian_fiber_mode(g, 6e-6)};
  const FiberCoupling fibre(modes, g.pixel_area(), 1.0);
  const double gram = mode_gram_matrix(modes, g.pixel_area())[0];
  const std::complex<double> o(0.3, -0.4);
  EXPECT_NEAR(fibre.power(&o), gram * std::norm(o), 1e-15);
  // The field equal to the mode: overlap = its norm², guided power = gram³ (gram ≈ 1 when normalised).
  const std::complex<double> self(gram, 0);
  EXPECT_NEAR(fibre.power(&self), gram * gram * gram, 1e-12);
  EXPECT_NEAR(gram, 1.0, 1e-6);
}

TEST(FiberCoupling, StepIndexModesWalkOffOverTheLength) {
  const Grid g = Grid::symmetric(96, 60e-6);
  const std::vector<FiberMode> modes = step_index_fiber_modes(g, 8e-6, 0.14, 1.55e-6);
  ASSERT_GT(modes.size(), 1u);
  const FiberCoupling short_fibre(modes, g.pixel_area(), 0.0), long_fibre(modes, g.pixel_area(), 0.37);
  std::vector<std::complex<double>> o(modes.size());
  for (size_t j = 0; j < o.size(); ++j) o[j] = std::polar(0.2 + 0.1 * double(j), 0.7 * double(j));
  const double p0 = short_fibre.power(o.data()), p1 = long_fibre.power(o.data());
  EXPECT_GT(p0, 0);
  EXPECT_GT(p1, 0);
  EXPECT_NE(p0, p1);  // the LP modes' phases walk off with the length
  // With L = 0 the form is the Gram matrix: P = oᴴ G o, real and non-negative.
  const std::vector<double> gram = mode_gram_matrix(modes, g.pixel_area());
  std::complex<double> want = 0;
  for (size_t j = 0; j < o.size(); ++j)
    for (size_t k = 0; k < o.size(); ++k) want += std::conj(o[j]) * o[k] * gram[j * o.size() + k];
  EXPECT_NEAR(p0, want.real(), 1e-15);
}

TEST(Photodetector, APixelIsTheSumOfItsSamplesPowerTimesTheSampleArea) {
  const int p = 3, s = 2, ns = p * s;
  const Photodetector det(p, s, 0.5);
  std::vector<std::complex<double>> samples(size_t(ns * ns));
  for (int i = 0; i < ns * ns; ++i) samples[size_t(i)] = std::complex<double>(0.1 * i, 1.0);
  std::vector<double> pixels;
  det.bin(samples.data(), pixels);
  ASSERT_EQ(pixels.size(), size_t(p * p));
  for (int py = 0; py < p; ++py)
    for (int px = 0; px < p; ++px) {
      double want = 0;
      for (int dy = 0; dy < s; ++dy)
        for (int dx = 0; dx < s; ++dx) want += std::norm(samples[size_t((py * s + dy) * ns + px * s + dx)]) * 0.5;
      EXPECT_DOUBLE_EQ(pixels[size_t(py * p + px)], want) << px << "," << py;
    }
}

TEST(Photodetector, ShotAndReadNoiseHaveTheirMeansAndVariances) {
  const DetectorNoise noise{1000.0, true, 5.0};
  ASSERT_TRUE(noise.active());
  EXPECT_FALSE((DetectorNoise{1000.0, false, 0.0}).active());
  {
    std::vector<double> quiet(4, 0.02);
    Rng untouched(7, 1), reference(7, 1);
    DetectorNoise{1000.0, false, 0.0}.apply(quiet, untouched);  // inactive: the values and the stream stay
    EXPECT_EQ(quiet, std::vector<double>(4, 0.02));
    EXPECT_EQ(untouched.normal(), reference.normal());
  }
  Rng rng(7, 1);
  const int n = 200000;
  std::vector<double> v(size_t(n), 0.02);  // 20 photo-electrons expected per pixel
  noise.apply(v, rng);
  const double mean = std::accumulate(v.begin(), v.end(), 0.0) / n;
  double var = 0;
  for (double x : v) var += (x - mean) * (x - mean);
  var /= n - 1;
  // In electrons: mean 20, variance 20 (Poisson) + 25 (read noise).
  EXPECT_NEAR(mean * 1000, 20.0, 0.05);
  EXPECT_NEAR(var * 1e6, 45.0, 0.6);
}

TEST(EdgeBandTilt, BalancedLightIsZeroAndOneSidedLightIsOne) {
  const int n = 5;
  std::vector<double> flat(size_t(n * n), 1.0);
  EXPECT_EQ(edge_band_tilt(flat, n, 1), 0.0);
  std::vector<double> left(size_t(n * n), 0.0);
  for (int y = 0; y < n; ++y) left[size_t(y * n)] = 1.0;  // all light in the left column
  EXPECT_DOUBLE_EQ(edge_band_tilt(left, n, 1), 1.0);       // |left − right| / total, rows balanced
  std::vector<double> corner(size_t(n * n), 0.0);
  corner[0] = 1.0;                                        // bottom-left: both axes
  EXPECT_DOUBLE_EQ(edge_band_tilt(corner, n, 2), 2.0);
  EXPECT_EQ(edge_band_tilt(std::vector<double>(size_t(n * n), 0.0), n, 1), 0.0);  // no light
}

}  // namespace
}  // namespace sapps

namespace sapps {
namespace {

// The on-axis Strehl meter: 1 for a flat (or piston-only) wavefront, and for a small random phase the
// Maréchal value exp(−σ²) of its piston-removed variance at the science wavelength.
TEST(StrehlMeter, FlatIsOneAndASmallPhaseFollowsMarechal) {
  const Grid pupil = Grid::symmetric(64, 0.5);
  ReadoutSpec spec;
  spec.pupil = pupil;
  spec.aperture = circular_aperture(pupil, 0.5);
  int inside = 0;
  for (double v : spec.aperture) inside += v != 0;
  spec.amplitude = 1.0 / std::sqrt(inside * pupil.pixel_area());
  spec.wavelength = 2.2e-6;  // sensing
  spec.focal_length = 1.8;
  spec.focal = Grid::symmetric(16, 50e-6);
  spec.polynomial_degree = 0;
  const double science = 1.55e-6;
  const StrehlMeter<double> meter(spec, science);
  EXPECT_NEAR(meter.ratio(nullptr, nullptr, nullptr), 1.0, 1e-12);
  std::vector<double> piston(size_t(pupil.n * pupil.n), 0.7);
  EXPECT_NEAR(meter.ratio(piston.data(), nullptr, nullptr), 1.0, 1e-12);
  // A tilt of ≈ 0.23 rad rms at the sensing wavelength, ≈ 0.33 rad at λ_sci (Strehl ≈ 0.9).
  std::vector<double> phase(size_t(pupil.n * pupil.n));
  const auto x = pupil.coords();
  for (int iy = 0; iy < pupil.n; ++iy)
    for (int ix = 0; ix < pupil.n; ++ix) phase[size_t(iy * pupil.n + ix)] = 0.4 * (x[size_t(ix)] + 0.6 * x[size_t(iy)]) / 0.25;
  double mean = 0, sq = 0;
  for (size_t p = 0; p < phase.size(); ++p) mean += spec.aperture[p] * phase[p];
  mean /= inside;
  for (size_t p = 0; p < phase.size(); ++p) sq += spec.aperture[p] * (phase[p] - mean) * (phase[p] - mean);
  const double sigma_sci = std::sqrt(sq / inside) * spec.wavelength / science;
  const double strehl = meter.ratio(phase.data(), nullptr, nullptr);
  EXPECT_LT(strehl, 1.0);
  EXPECT_NEAR(strehl, std::exp(-sigma_sci * sigma_sci), 0.01);  // Maréchal holds to O(σ⁴)
}

}  // namespace
}  // namespace sapps
