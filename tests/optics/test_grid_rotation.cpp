// A grid seen rotated (optics/grid_rotation.hpp): quarter turns are exact permutations, any angle
// reproduces a linear field exactly (bilinear interpolation), and a turn and its inverse give back
// a smooth field.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/error.hpp"
#include "optics/grid_rotation.hpp"

namespace sapps {
namespace {

constexpr int kN = 64;

std::vector<double> field(double (*f)(double, double)) {
  std::vector<double> v(size_t(kN) * kN);
  for (int y = 0; y < kN; ++y)
    for (int x = 0; x < kN; ++x) v[size_t(y) * kN + x] = f(x, y);
  return v;
}

TEST(GridRotation, AQuarterTurnIsAnExactPermutation) {
  const auto in = field([](double x, double y) { return x + 1000 * y; });
  for (int q = 1; q <= 3; ++q) {
    std::vector<double> out(in.size(), 0.0);
    GridRotation(kN, q * M_PI / 2).add(in.data(), 1.0, out.data());
    for (int y = 0; y < kN; ++y)
      for (int x = 0; x < kN; ++x) {
        // The source of (x, y) is R(−qπ/2)(x, y) about the centre.
        const int sx = q == 1 ? y : q == 2 ? kN - 1 - x : kN - 1 - y;
        const int sy = q == 1 ? kN - 1 - x : q == 2 ? kN - 1 - y : x;
        ASSERT_EQ(out[size_t(y) * kN + x], in[size_t(sy) * kN + sx]) << q << " " << x << " " << y;
      }
  }
  EXPECT_TRUE(GridRotation().identity());
  EXPECT_FALSE(GridRotation(kN, M_PI / 2).identity());
  EXPECT_THROW(GridRotation(1, 0.3), InputError);
}

TEST(GridRotation, AnyAngleCarriesALinearFieldExactly) {
  // f(r) = a·r + b, seen rotated by θ: f(R(−θ) r), wherever the source lies inside the grid.
  const double a = 0.7, b = -1.3, mid = 0.5 * (kN - 1);
  const auto in = field([](double x, double y) { return 0.7 * x - 1.3 * y + 2.0; });
  for (double theta : {0.3, 1.0, 2.5, -0.8}) {
    std::vector<double> out(in.size(), 1.0);  // add() accumulates: start from 1
    GridRotation(kN, theta).add(in.data(), 2.0, out.data());
    const double c = std::cos(theta), s = std::sin(theta);
    int inside = 0;
    for (int y = 0; y < kN; ++y)
      for (int x = 0; x < kN; ++x) {
        const double sx = mid + c * (x - mid) + s * (y - mid), sy = mid - s * (x - mid) + c * (y - mid);
        if (sx < 0 || sy < 0 || sx > kN - 1 || sy > kN - 1) continue;
        ++inside;
        ASSERT_NEAR(out[size_t(y) * kN + x], 1.0 + 2.0 * (a * sx + b * sy + 2.0), 1e-5) << theta << " " << x << " " << y;
      }
    EXPECT_GT(inside, kN * kN / 2);
  }
}

TEST(GridRotation, ATurnAndItsInverseGiveBackASmoothField) {
  const auto in = field([](double x, double y) { return std::sin(0.15 * x) * std::cos(0.1 * y); });
  std::vector<double> there(in.size(), 0.0), back(in.size(), 0.0);
  GridRotation(kN, 0.6).add(in.data(), 1.0, there.data());
  GridRotation(kN, -0.6).add(there.data(), 1.0, back.data());
  double worst = 0;
  const double mid = 0.5 * (kN - 1);
  for (int y = 0; y < kN; ++y)
    for (int x = 0; x < kN; ++x)
      if (std::hypot(x - mid, y - mid) < 0.45 * kN) worst = std::max(worst, std::abs(back[size_t(y) * kN + x] - in[size_t(y) * kN + x]));
  EXPECT_LT(worst, 0.01);  // bilinear interpolation's smoothing of a 40-pixel wave, twice
}

}  // namespace
}  // namespace sapps
