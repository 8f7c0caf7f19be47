// SSIM against hand-computed values. Notation: with R = data_range, C1 = (0.01 R)^2,
// C2 = (0.03 R)^2; for one window of NP samples, ux = Σx/NP, vx = NP/(NP-1) (Σx²/NP - ux²), etc.
#include <gtest/gtest.h>

#include <vector>

#include "core/error.hpp"
#include "core/rng.hpp"
#include "optics/ssim.hpp"

namespace sapps {
namespace {

// One 7-sample window where x has a single 1 and y is all 0, R = 1:
//   ux = 1/7, uy = 0, vx = 7/6 (1/7 - 1/49) = 1/7, vy = vxy = 0,
//   S = (0 + C1)(0 + C2) / ((1/49 + C1)(1/7 + C2)), C1 = 1e-4, C2 = 9e-4.
const double kC1 = 1e-4, kC2 = 9e-4;
const double kSpike7 = kC1 * kC2 / ((1.0 / 49 + kC1) * (1.0 / 7 + kC2));  // ≈ 3.0527e-5

TEST(Ssim, IdenticalImagesGiveOne) {
  Rng rng(7, 0);
  std::vector<double> a(20 * 17);
  for (double& v : a) v = rng.uniform();
  EXPECT_DOUBLE_EQ(ssim_2d(a.data(), a.data(), 20, 17, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(ssim_1d(a.data(), a.data(), int(a.size()), 1.0), 1.0);
}

TEST(Ssim, OneWindowSpikeByHand) {
  const std::vector<double> x{0, 0, 0, 1, 0, 0, 0}, y(7, 0.0);
  EXPECT_NEAR(kSpike7, 3.0527e-5, 1e-8);
  EXPECT_NEAR(ssim_1d(x.data(), y.data(), 7, 1.0), kSpike7, 1e-15);
  EXPECT_NEAR(ssim_1d(y.data(), x.data(), 7, 1.0), kSpike7, 1e-15);  // symmetric
}

TEST(Ssim, MeanOverCroppedRegionOnly) {
  // n = 9, window 7: valid centres 3, 4, 5 (pad 3). The spike at index 0 is inside the window of
  // centre 3 only; the windows of centres 4 and 5 see zeros in both signals, where
  // S = C1 C2 / (C1 C2) = 1. So the mean is (kSpike7 + 1 + 1) / 3.
  std::vector<double> x(9, 0.0), y(9, 0.0);
  x[0] = 1;
  EXPECT_NEAR(ssim_1d(x.data(), y.data(), 9, 1.0), (kSpike7 + 2.0) / 3.0, 1e-15);
}

TEST(Ssim, ConstantImages2dByHand) {
  // 7x7 constants a = 0.25 and b = 0.5 (binary fractions: the window sums and means are exact),
  // R = 1: all variances vanish, so S = (2ab + C1) / (a² + b² + C1) = 0.2501 / 0.3126.
  const std::vector<double> x(49, 0.25), y(49, 0.5);
  EXPECT_NEAR(ssim_2d(x.data(), y.data(), 7, 7, 1.0), 0.2501 / 0.3126, 1e-15);
}

TEST(Ssim, FiveByFiveShrinksWindowToFive) {
  // 5x5 image, window shrinks to 5 (NP = 25, one valid pixel). x has 1 at the centre, y = 2x,
  // R = 2 so C1 = 4e-4, C2 = 3.6e-3:
  //   ux = 1/25, uy = 2/25; vx = 25/24 (1/25 - 1/625) = 1/25, vy = 4/25, vxy = 2/25;
  //   S = (2·2/625 + C1)(4/25 + C2) / ((5/625 + C1)(5/25 + C2)).
  std::vector<double> x(25, 0.0), y(25, 0.0);
  x[12] = 1;
  y[12] = 2;
  const double c1 = 4e-4, c2 = 3.6e-3;
  const double expected =
      (4.0 / 625 + c1) * (4.0 / 25 + c2) / ((5.0 / 625 + c1) * (5.0 / 25 + c2));
  EXPECT_EQ(ssim_window(5), 5);
  EXPECT_NEAR(ssim_2d(x.data(), y.data(), 5, 5, 2.0), expected, 1e-14);
  // 6 is even: the largest odd window that fits is 5.
  EXPECT_EQ(ssim_window(6), 5);
  // With shrinking disabled the call fails as skimage does.
  SsimParams strict;
  strict.shrink_window = false;
  EXPECT_THROW(ssim_2d(x.data(), y.data(), 5, 5, 2.0, strict), InputError);
  EXPECT_THROW(ssim_window(2), InputError);
}

TEST(Ssim, RejectsBadInput) {
  const std::vector<double> x(49, 0.0);
  EXPECT_THROW(ssim_2d(x.data(), x.data(), 7, 7, 0.0), InputError);
  SsimParams even;
  even.win_size = 6;
  EXPECT_THROW(ssim_2d(x.data(), x.data(), 7, 7, 1.0, even), InputError);
}

TEST(Ssim, ThesisOneDimensionalQuirk) {
  // ref = 25 zeros with 3.017 at index 12, R = 3.017. SSIM is invariant to scaling the images
  // and R together, so a window holding only the spike gives kSpike7 (computed with R = 1).
  std::vector<double> ref(25, 0.0);
  ref[12] = kThesisSsimDataRange;
  EXPECT_DOUBLE_EQ(thesis_ssim(ref.data()), 1.0);
  // All-zero focal power: of the 19 valid centres (3..21), the 7 with |c - 12| <= 3 contain the
  // spike (kSpike7 each); the other 12 see zeros in both signals (1 each).
  const std::vector<double> zeros(25, 0.0);
  EXPECT_NEAR(thesis_ssim(zeros.data()), (7 * kSpike7 + 12.0) / 19.0, 1e-14);
  // The unaberrated centre sample is 3.0175 (not 3.017), the other samples tiny: close to 1.
  std::vector<double> near = ref;
  near[12] = 3.0175234;
  EXPECT_GT(thesis_ssim(near.data()), 0.999);
  EXPECT_LT(thesis_ssim(near.data()), 1.0);
}

}  // namespace
}  // namespace sapps
