#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <vector>

#include "core/error.hpp"
#include "core/rng.hpp"
#include "optics/aperture.hpp"
#include "optics/grid.hpp"
#include "optics/strehl.hpp"

namespace sapps {
namespace {

TEST(Strehl, ReferencePeakIsFirstMaximum) {
  const std::vector<double> ref{0.1, 0.5, 0.2, 0.5, 0.0};
  const auto r = make_strehl_reference(ref.data(), 5);
  EXPECT_EQ(r.peak_index, 1);  // numpy argmax keeps the first of equal maxima
  EXPECT_EQ(r.peak_value, 0.5);
  EXPECT_DOUBLE_EQ(strehl_ratio(ref.data(), r), 1.0);
}

TEST(Strehl, FocalPlaneRatioWithPowerScale) {
  // Reference PSF of total power 1, the aberrated beam carries 3.9e12 (as in A§9).
  const std::vector<double> ref{0.01, 0.02, 0.9, 0.02, 0.01};
  const auto r = make_strehl_reference(ref.data(), 5);
  std::vector<double> aberrated{0.1, 0.3, 0.45, 0.1, 0.05};
  for (double& v : aberrated) v *= 3.9e12;
  // SR = I(peak of ref) / (max ref · 3.9e12) = 0.45 / 0.9 = 0.5; the aberrated maximum moving
  // elsewhere does not matter.
  EXPECT_NEAR(strehl_ratio(aberrated.data(), r, 3.9e12), 0.5, 1e-15);
  EXPECT_THROW(strehl_ratio(aberrated.data(), r, 0.0), InputError);
  const std::vector<double> dark(5, 0.0);
  EXPECT_THROW(make_strehl_reference(dark.data(), 5), InputError);
}

TEST(Strehl, MarechalByHandIgnoresOutsideAndPiston) {
  // 3x3 grid, aperture = 4 pixels. Phases 10 ± 0.1, 10 ± 0.3: mean 10 (piston), variance
  // (0.01 + 0.01 + 0.09 + 0.09) / 4 = 0.05. Pixels outside hold junk that must not count.
  const std::vector<double> mask{0, 1, 0, 1, 0, 1, 0, 1, 0};
  const std::vector<double> phase{99, 10.1, -50, 9.9, 1e9, 10.3, 7, 9.7, -3};
  const auto pix = mask_pixels(mask);
  ASSERT_EQ(pix, (std::vector<int>{1, 3, 5, 7}));
  EXPECT_NEAR(piston_removed_variance(phase.data(), pix), 0.05, 1e-13);
  EXPECT_NEAR(marechal_strehl(phase.data(), pix), std::exp(-0.05), 1e-13);
  EXPECT_THROW(piston_removed_variance(phase.data(), {}), InputError);
}

TEST(Strehl, MarechalAgreesWithFocalPlaneForSmallAberration) {
  // For a uniformly illuminated pupil the on-axis intensity is |Σ e^{iφ}|², so the focal-plane
  // Strehl is |mean e^{iφ}|² against the flat pupil. For σ² = 0.01 rad² Maréchal differs from it
  // by O(σ⁴) ~ 1e-4.
  const Grid g = Grid::symmetric(64, 1.0);
  const auto ap = circular_aperture(g, 1.0);
  const auto pix = mask_pixels(ap);
  Rng rng(3, 1);
  std::vector<double> phase(g.size(), 0.0);
  for (int i : pix) phase[i] = 5.0 + 0.1 * rng.normal();  // piston 5 rad must not matter
  std::complex<double> sum = 0;
  for (int i : pix) sum += std::polar(1.0, phase[i]);
  const double n = double(pix.size());
  const std::vector<double> ref_on_axis{n * n};  // flat pupil: |Σ 1|²
  const std::vector<double> on_axis{std::norm(sum)};
  const double sr_focal = strehl_ratio(on_axis.data(), make_strehl_reference(ref_on_axis.data(), 1));
  const double var = piston_removed_variance(phase.data(), pix);
  EXPECT_NEAR(var, 0.01, 1e-3);
  EXPECT_NEAR(marechal_strehl(phase.data(), pix), sr_focal, 2e-4);
  EXPECT_LT(sr_focal, 1.0);
}

}  // namespace
}  // namespace sapps
