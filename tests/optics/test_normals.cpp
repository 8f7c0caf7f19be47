// fill_standard_normal: the batch Box-Muller used by both screen kinds.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "optics/static_screen.hpp"

namespace sapps {
namespace {

TEST(FillStandardNormal, MomentsAndTailsOfAStandardNormal) {
  const size_t n = size_t(1) << 22;
  std::vector<double> v(n);
  Rng rng(77);
  fill_standard_normal(rng, v.data(), n);
  double m1 = 0, m2 = 0, m3 = 0, m4 = 0;
  size_t beyond3 = 0;
  for (double x : v) {
    m1 += x, m2 += x * x, m3 += x * x * x, m4 += x * x * x * x;
    beyond3 += std::abs(x) > 3;
  }
  m1 /= n, m2 /= n, m3 /= n, m4 /= n;
  // 4 standard errors: sqrt(1/n), sqrt(2/n), sqrt(15/n), sqrt(96/n).
  EXPECT_NEAR(m1, 0.0, 4 * std::sqrt(1.0 / n));
  EXPECT_NEAR(m2, 1.0, 4 * std::sqrt(2.0 / n));
  EXPECT_NEAR(m3, 0.0, 4 * std::sqrt(15.0 / n));
  EXPECT_NEAR(m4, 3.0, 4 * std::sqrt(96.0 / n));
  const double p3 = std::erfc(3 / std::sqrt(2.0));  // 0.0026998
  EXPECT_NEAR(beyond3 / double(n), p3, 4 * std::sqrt(p3 / n));
  // Neighbours (the two values of a Box-Muller pair, and across pairs) are uncorrelated.
  double c_in = 0, c_across = 0;
  for (size_t i = 0; i + 2 < n; i += 2) c_in += v[i] * v[i + 1], c_across += v[i + 1] * v[i + 2];
  EXPECT_NEAR(c_in / (n / 2), 0.0, 4 / std::sqrt(n / 2.0));
  EXPECT_NEAR(c_across / (n / 2), 0.0, 4 / std::sqrt(n / 2.0));
}

TEST(FillStandardNormal, DeterministicPrefixesAndFloatIsTheRoundedDouble) {
  for (size_t count : {size_t(1), size_t(7), size_t(512), size_t(513), size_t(1001)}) {
    std::vector<double> a(count), b(count + 1);
    std::vector<float> f(count);
    Rng ra(5), rb(5), rf(5);
    fill_standard_normal(ra, a.data(), count);
    fill_standard_normal(rb, b.data(), count + 1);
    fill_standard_normal(rf, f.data(), count);
    for (size_t i = 0; i < count; ++i) {
      EXPECT_EQ(a[i], b[i]) << count << " " << i;
      EXPECT_EQ(f[i], float(a[i])) << count << " " << i;
    }
  }
}

}  // namespace
}  // namespace sapps
