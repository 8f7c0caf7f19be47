// Statistics of static and extruded screens against von Kármán theory and the reference's
// 200-screen means (tests/data/ao-reference/statistics.json). Sample counts are chosen so that
// each 5 % tolerance is at least ~3 standard errors of the mean; the errors are printed.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <tuple>
#include <nlohmann/json.hpp>
#include <vector>

#include "core/error.hpp"
#include "optics/aperture.hpp"
#include "optics/infinite_screen.hpp"
#include "optics/layered_atmosphere.hpp"
#include "optics/static_screen.hpp"
#include "optics/von_karman.hpp"

namespace sapps {
namespace {

constexpr double kD = 0.5, kL0 = 10.0;
const double kR0Weak = 0.1578855202697057;   // 0.25 m at 2.2 µm seen at 1.5 µm
const double kR0Strong = 0.0631542081078823;  // 0.10 m at 2.2 µm seen at 1.5 µm

struct Moments {
  double sum = 0, sum2 = 0;
  int n = 0;
  void add(double v) { sum += v, sum2 += v * v, ++n; }
  double mean() const { return sum / n; }
  double se() const { return std::sqrt(std::max(0.0, sum2 / n - mean() * mean()) / n); }
};

// Per-screen aperture variances (binary disk of diameter kD, as the reference) and structure
// functions along x and y averaged over the whole screen.
class ScreenStats {
 public:
  ScreenStats(const Grid& grid, std::vector<int> lags) : grid_(grid), lags_(std::move(lags)), dx_(lags_.size()), dy_(lags_.size()) {
    const std::vector<double> mask = circular_aperture(grid, kD);
    for (int i = 0; i < grid.size(); ++i)
      if (mask[i] > 0) pupil_.push_back(i);
  }
  template <class Real>
  void add(const Real* p) {
    const int n = grid_.n;
    // Least-squares fit of 1, x, y: on the symmetric disk the three are orthogonal.
    double s = 0, sx = 0, sy = 0, sxx = 0, syy = 0;
    for (int i : pupil_) {
      const double v = p[i], x = grid_.coord(i % n), y = grid_.coord(i / n);
      s += v, sx += v * x, sy += v * y, sxx += x * x, syy += y * y;
    }
    const double N = double(pupil_.size()), m = s / N, a = sx / sxx, b = sy / syy;
    double rp = 0, rt = 0;
    for (int i : pupil_) {
      const double v = p[i] - m;
      const double w = v - a * grid_.coord(i % n) - b * grid_.coord(i / n);
      rp += v * v, rt += w * w;
    }
    piston_removed.add(rp / N);
    tiptilt_removed.add(rt / N);
    for (size_t k = 0; k < lags_.size(); ++k) {
      const int L = lags_[k];
      double ssx = 0, ssy = 0;
      for (int iy = 0; iy < n; ++iy)
        for (int ix = 0; ix + L < n; ++ix) {
          const double d = double(p[iy * n + ix + L]) - double(p[iy * n + ix]);
          ssx += d * d;
        }
      for (int iy = 0; iy + L < n; ++iy)
        for (int ix = 0; ix < n; ++ix) {
          const double d = double(p[(iy + L) * n + ix]) - double(p[iy * n + ix]);
          ssy += d * d;
        }
      dx_[k].add(ssx / (double(n) * (n - L)));
      dy_[k].add(ssy / (double(n) * (n - L)));
    }
  }
  const Moments& dx(int lag) const { return dx_[index(lag)]; }
  const Moments& dy(int lag) const { return dy_[index(lag)]; }

  Moments piston_removed, tiptilt_removed;

 private:
  size_t index(int lag) const {
    for (size_t k = 0; k < lags_.size(); ++k)
      if (lags_[k] == lag) return k;
    throw std::out_of_range("lag");
  }
  Grid grid_;
  std::vector<int> lags_;
  std::vector<int> pupil_;
  std::vector<Moments> dx_, dy_;
};

// Relative deviation of a sample mean from a reference, printed with its standard error.
double report(const char* what, const Moments& m, double reference) {
  const double rel = m.mean() / reference - 1;
  std::printf("  %-34s %10.5f  ref %10.5f  %+6.2f %%  (SE %.2f %%)\n", what, m.mean(), reference, 100 * rel,
              100 * m.se() / reference);
  return rel;
}

nlohmann::json reference_statistics() {
  std::ifstream f(std::string(SAPPS_TEST_DATA) + "/ao-reference/statistics.json");
  return nlohmann::json::parse(f)["statistics"];
}

// Checks a mean against the reference's 200-screen mean within 3 combined standard errors.
void expect_matches_fixture(const char* what, const Moments& m, const nlohmann::json& ref) {
  const double mean = ref["mean"], se = ref["standard_error_of_mean"];
  const double z = (m.mean() - mean) / std::sqrt(m.se() * m.se() + se * se);
  std::printf("  %-34s ours %.4f ± %.4f, reference %.4f ± %.4f: %+.2f %% (%+.2f combined SE)\n", what, m.mean(), m.se(), mean,
              se, 100 * (m.mean() / mean - 1), z);
  EXPECT_LT(std::abs(z), 3.0) << what;
}

// ---------------------------------------------------------------------------------------------
// (a) static screens on the 240² pupil

// pairs: 2·pairs screens, from generate_pair (complex FFT, Re and Im) or, with single, from
// generate (Hermitian half spectrum, complex-to-real FFT).
void check_static(double r0, int pairs, uint64_t seed, const char* fixture_key, bool single) {
  const Grid grid = Grid::symmetric(240, 0.5);
  const StaticScreenGenerator gen(grid, kL0);
  const VonKarman vk(r0, kL0);
  ScreenStats stats(grid, {1, 2, 4, 16, 64});
  Rng rng(seed);
  std::vector<double> a(grid.size()), b(grid.size());
  for (int k = 0; k < pairs; ++k) {
    if (single) {
      gen.generate(rng, r0, a.data());
      gen.generate(rng, r0, b.data());
    } else {
      gen.generate_pair(rng, r0, a.data(), b.data());
    }
    stats.add(a.data());
    stats.add(b.data());
  }
  std::printf("static screens (%s), r0 = %.6f m, %d screens:\n", single ? "generate" : "generate_pair", r0, 2 * pairs);
  EXPECT_LT(std::abs(report("tip/tilt-removed variance", stats.tiptilt_removed, vk.variance_tiptilt_removed(kD))), 0.05);
  EXPECT_LT(std::abs(report("piston-removed variance", stats.piston_removed, vk.variance_piston_removed(kD))), 0.05);
  for (int lag : {4, 16, 64}) {
    const double th = vk.structure_function(lag * grid.delta);
    char name[64];
    std::snprintf(name, sizeof name, "D_x(%d px)", lag);
    EXPECT_LT(std::abs(report(name, stats.dx(lag), th)), 0.05) << name;
    std::snprintf(name, sizeof name, "D_y(%d px)", lag);
    EXPECT_LT(std::abs(report(name, stats.dy(lag), th)), 0.05) << name;
  }
  // At 1-2 px the FFT grid's Nyquist cut (240 cycles/m) takes 8 % / 2.4 % off the theory; the
  // screens match the method's exact expectation instead.
  for (int lag : {1, 2}) {
    const double expected = gen.expected_structure_function(lag * grid.delta, 0, r0);
    char name[64];
    std::snprintf(name, sizeof name, "D_x(%d px) vs method's expectation", lag);
    EXPECT_LT(std::abs(report(name, stats.dx(lag), expected)), 0.02) << name;
    std::snprintf(name, sizeof name, "  (theory at %d px)", lag);
    report(name, stats.dx(lag), vk.structure_function(lag * grid.delta));
  }
  const nlohmann::json ref = reference_statistics()[fixture_key];
  expect_matches_fixture("fixture: tip/tilt removed", stats.tiptilt_removed, ref["phase_var_tt_removed_rad2_at_1p5um"]);
  expect_matches_fixture("fixture: piston removed", stats.piston_removed, ref["phase_var_piston_removed_rad2_at_1p5um"]);
}

TEST(StaticScreenStatistics, WeakTurbulenceMatchesTheoryAndReference) { check_static(kR0Weak, 800, 101, "r0_0.25", false); }
TEST(StaticScreenStatistics, StrongTurbulenceMatchesTheoryAndReference) { check_static(kR0Strong, 400, 202, "r0_0.10", false); }
// The piston-removed variance has a per-screen spread of ~75 %: 2400 screens put the 5 %
// tolerance at 3 standard errors (the pair runs above, 800-1600 screens, are at 1.8-2.7).
TEST(StaticScreenStatistics, SingleScreensWeakTurbulenceMatchTheoryAndReference) {
  check_static(kR0Weak, 1200, 303, "r0_0.25", true);
}
TEST(StaticScreenStatistics, SingleScreensStrongTurbulenceMatchTheoryAndReference) {
  check_static(kR0Strong, 1200, 404, "r0_0.10", true);
}

TEST(StaticScreenStatistics, OtherGridSizesMatchTheMethodsExpectation) {
  // Odd and non-240 grids: the structure function at small lags equals the exact expectation of
  // the discrete method (within sampling error).
  for (int n : {63, 96}) {
    const Grid grid = Grid::symmetric(n, 0.2);
    const StaticScreenGenerator gen(grid, kL0, 8);
    ScreenStats stats(grid, {1, 3});
    Rng rng(n);
    std::vector<float> a(grid.size()), b(grid.size());
    ScreenStats singles(grid, {1, 3});
    for (int k = 0; k < 200; ++k) {
      gen.generate_pair(rng, 0.1, a.data(), b.data());
      stats.add(a.data());
      stats.add(b.data());
      gen.generate(rng, 0.1, a.data());
      singles.add(a.data());
      gen.generate(rng, 0.1, a.data());
      singles.add(a.data());
    }
    for (const ScreenStats* st : {&stats, &singles})
      for (int lag : {1, 3}) {
        EXPECT_NEAR(st->dx(lag).mean() / gen.expected_structure_function(lag * grid.delta, 0, 0.1), 1.0, 0.04) << n;
        EXPECT_NEAR(st->dy(lag).mean() / gen.expected_structure_function(0, lag * grid.delta, 0.1), 1.0, 0.04) << n;
      }
  }
}

// ---------------------------------------------------------------------------------------------
// (b) extruded screens: each env starts from its own static screen and moves 2 screen widths, so
// the screen seen consists of extruded columns only.

ScreenStats extruded_stats(double extra_pixel_p, int envs, uint64_t seed) {
  const Grid grid = Grid::symmetric(240, 0.5);
  const StaticScreenGenerator gen(grid, kL0);
  const InfiniteScreenModel model(grid, kL0, 0, extra_pixel_p);
  ScreenStats stats(grid, {1, 4, 16, 32, 120});
  InfiniteScreen<float> screen(model, gen, kR0Weak, ShiftInterpolation::linear);
  std::vector<float> p(grid.size());
  for (int e = 0; e < envs; ++e) {
    Rng rng(seed, e);
    screen.reset(rng);
    screen.advance(2 * grid.n * grid.delta, rng);
    screen.stored_screen(p.data());
    stats.add(p.data());
  }
  return stats;
}

TEST(ExtrudedScreenStatistics, FarReachingStencilMatchesTheory) {
  // Stencil extra pixels at Geometric(0.05) distances (mean 20 columns back).
  const VonKarman vk(kR0Weak, kL0);
  const double delta = 0.5 / 240;
  const ScreenStats s = extruded_stats(0.05, 800, 7);
  std::printf("extruded screens, stencil p = 0.05, 800 envs after 2 widths:\n");
  EXPECT_LT(std::abs(report("tip/tilt-removed variance", s.tiptilt_removed, vk.variance_tiptilt_removed(kD))), 0.05);
  report("piston-removed variance", s.piston_removed, vk.variance_piston_removed(kD));
  for (int lag : {4, 16, 32}) {
    const double th = vk.structure_function(lag * delta);
    char name[64];
    std::snprintf(name, sizeof name, "D_x(%d px)", lag);
    EXPECT_LT(std::abs(report(name, s.dx(lag), th)), 0.05) << name;
    std::snprintf(name, sizeof name, "D_y(%d px)", lag);
    EXPECT_LT(std::abs(report(name, s.dy(lag), th)), 0.05) << name;
  }
  report("D_x(120 px)", s.dx(120), vk.structure_function(120 * delta));
  report("D_y(120 px)", s.dy(120), vk.structure_function(120 * delta));
}

// (c) several layers: three extruded layers with 60 / 30 / 10 % of Cn², moved by different whole-pixel
// distances, summed by LayeredAtmosphere: one von Kármán screen of the total r0.
TEST(LayeredScreenStatistics, ThreeLayersAddUpToOneVonKarmanScreen) {
  const Grid grid = Grid::symmetric(240, 0.5);
  const StaticScreenGenerator gen(grid, kL0);
  const InfiniteScreenModel model(grid, kL0, 0, 0.05);
  const VonKarman vk(kR0Weak, kL0);
  ScreenStats stats(grid, {1, 4, 16, 32});
  LayeredAtmosphere<float> atmosphere(model, gen, {0.6, 0.3, 0.1}, kR0Weak, ShiftInterpolation::linear);
  const double width = grid.n * grid.delta;
  for (int e = 0; e < 800; ++e) {
    Rng rng(11, e);
    atmosphere.reset(rng);
    atmosphere.advance({2 * width, 2.5 * width, 3 * width}, rng);
    stats.add(atmosphere.phase());
  }
  std::printf("three layers (60/30/10 %% of Cn²), stencil p = 0.05, 800 envs:\n");
  EXPECT_LT(std::abs(report("tip/tilt-removed variance", stats.tiptilt_removed, vk.variance_tiptilt_removed(kD))), 0.05);
  EXPECT_LT(std::abs(report("piston-removed variance", stats.piston_removed, vk.variance_piston_removed(kD))), 0.05);
  for (int lag : {1, 4, 16, 32}) {
    const double th = vk.structure_function(lag * grid.delta);
    char name[64];
    std::snprintf(name, sizeof name, "D_x(%d px)", lag);
    EXPECT_LT(std::abs(report(name, stats.dx(lag), th)), 0.05) << name;
    std::snprintf(name, sizeof name, "D_y(%d px)", lag);
    EXPECT_LT(std::abs(report(name, stats.dy(lag), th)), 0.05) << name;
  }
  // r0 only scales the sum: halving it multiplies the phase by 2^(5/6).
  std::vector<float> before(atmosphere.phase(), atmosphere.phase() + grid.size());
  atmosphere.set_r0(kR0Weak / 2);
  const float* after = atmosphere.phase();
  for (int i = 0; i < grid.size(); i += 997) EXPECT_NEAR(after[i], before[i] * std::pow(2.0, 5.0 / 6), 1e-4 * (1 + std::fabs(before[i])));
  EXPECT_THROW(LayeredAtmosphere<float>(model, gen, {0.5, 0.4}, 0.1, ShiftInterpolation::linear), InputError);
}

// The structure function along x and y over pairs of points both inside the aperture: a rotated
// layer is exact there, and only there (its grid's corners take the edge's values).
struct AperturePairs {
  AperturePairs(const Grid& grid, std::vector<int> lags) : n(grid.n), lags(std::move(lags)), dx(this->lags.size()), dy(this->lags.size()) {
    inside = circular_aperture(grid, kD);
  }
  template <class Real>
  void add(const Real* p) {
    for (size_t k = 0; k < lags.size(); ++k) {
      const int L = lags[k];
      double sx = 0, sy = 0;
      int64_t cx = 0, cy = 0;
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
          if (inside[y * n + x] == 0) continue;
          if (x + L < n && inside[y * n + x + L] > 0) {
            const double d = double(p[y * n + x + L]) - double(p[y * n + x]);
            sx += d * d, ++cx;
          }
          if (y + L < n && inside[(y + L) * n + x] > 0) {
            const double d = double(p[(y + L) * n + x]) - double(p[y * n + x]);
            sy += d * d, ++cy;
          }
        }
      dx[k].add(sx / double(cx));
      dy[k].add(sy / double(cy));
    }
  }
  int n;
  std::vector<int> lags;
  std::vector<double> inside;
  std::vector<Moments> dx, dy;
};

// Layers blowing along their own directions (each seen turned, optics/grid_rotation.hpp): the sum
// keeps von Kármán's statistics along x and y over the aperture, and a layer flows the way it is turned.
TEST(LayeredScreenStatistics, LayersAlongTheirOwnDirectionsStayVonKarmanAndFlowThatWay) {
  const Grid grid = Grid::symmetric(240, 0.5);
  const StaticScreenGenerator gen(grid, kL0);
  const InfiniteScreenModel model(grid, kL0, 0, 0.05);
  const VonKarman vk(kR0Weak, kL0);
  ScreenStats stats(grid, {4});
  const std::vector<int> lags = {4, 16, 32};
  AperturePairs pairs(grid, lags);
  LayeredAtmosphere<float> atmosphere(model, gen, {0.7, 0.3}, kR0Weak, ShiftInterpolation::linear);
  atmosphere.set_directions({30 * M_PI / 180, 120 * M_PI / 180});
  const double width = grid.n * grid.delta;
  for (int e = 0; e < 600; ++e) {
    Rng rng(12, e);
    atmosphere.reset(rng);
    atmosphere.advance({2 * width, 2.5 * width}, rng);
    stats.add(atmosphere.phase());
    pairs.add(atmosphere.phase());
  }
  std::printf("two layers (70 %% at 30°, 30 %% at 120°), 600 envs:\n");
  EXPECT_LT(std::abs(report("tip/tilt-removed variance", stats.tiptilt_removed, vk.variance_tiptilt_removed(kD))), 0.05);
  for (size_t k = 0; k < lags.size(); ++k) {
    const double th = vk.structure_function(lags[k] * grid.delta);
    char name[64];
    std::snprintf(name, sizeof name, "D_x(%d px) in the aperture", lags[k]);
    EXPECT_LT(std::abs(report(name, pairs.dx[k], th)), 0.05) << name;
    std::snprintf(name, sizeof name, "D_y(%d px) in the aperture", lags[k]);
    EXPECT_LT(std::abs(report(name, pairs.dy[k], th)), 0.05) << name;
  }
  EXPECT_THROW(atmosphere.set_directions({0.1}), InputError);

  // One layer moved by 6 pixels: of all whole-pixel displacements δ, the one that best maps the phase
  // before onto the phase after (φ_after(r) ≈ φ_before(r − δ)). Unturned, the reference's flow: the
  // phase moves 6 pixels towards −x. Turned by 30° (from +x towards +y): −6·(cos 30°, sin 30°) ≈ (−5, −3).
  LayeredAtmosphere<double> one(model, gen, {1.0}, kR0Weak, ShiftInterpolation::linear);
  const int n = grid.n;
  Rng rng(5, 1);
  for (const auto& [degrees, want_dx, want_dy] : std::vector<std::tuple<double, int, int>>{{0, -6, 0}, {30, -5, -3}, {-120, 3, 5}}) {
    one.set_directions({degrees * M_PI / 180});
    one.reset(rng);
    const std::vector<double> before(one.phase(), one.phase() + grid.size());
    one.advance({6 * grid.delta}, rng);
    const double* after = one.phase();
    int best_dx = 99, best_dy = 99;
    double best = 1e300;
    for (int dy = -6; dy <= 6; ++dy)
      for (int dx = -6; dx <= 6; ++dx) {
        double sum = 0;
        for (int y = 60; y < n - 60; ++y)
          for (int x = 60; x < n - 60; ++x) {
            const double d = after[y * n + x] - before[(y - dy) * n + (x - dx)];
            sum += d * d;
          }
        if (sum < best) best = sum, best_dx = dx, best_dy = dy;
      }
    EXPECT_EQ(best_dx, want_dx) << degrees;
    EXPECT_EQ(best_dy, want_dy) << degrees;
  }
  // Turned by a quarter turn the phase moves towards −y exactly: φ_after(x, y) = φ_before(x, y + 4).
  one.set_directions({M_PI / 2});
  one.reset(rng);
  const std::vector<double> start(one.phase(), one.phase() + grid.size());
  one.advance({4 * grid.delta}, rng);
  double worst = 0;
  for (int y = 0; y + 4 < n; ++y)
    for (int x = 0; x < n; ++x) worst = std::max(worst, std::abs(one.phase()[y * n + x] - start[(y + 4) * n + x]));
  EXPECT_LT(worst, 1e-9);
}

TEST(ExtrudedScreenStatistics, ReferenceStencilShortRangeRightLargeScaleDeficient) {
  // The reference's stencil (Geometric(0.5): extra pixels within ~10 columns of the edge) keeps
  // the small scales and the statistics along y, but loses large-scale structure along x: the AR
  // process forgets what lies beyond its stencil. This pins that known behaviour of the
  // reference (HCIPy InfiniteAtmosphericLayer, stencil_length 2).
  const VonKarman vk(kR0Weak, kL0);
  const double delta = 0.5 / 240;
  const ScreenStats s = extruded_stats(0.5, 400, 8);
  std::printf("extruded screens, reference stencil p = 0.5, 400 envs after 2 widths:\n");
  report("tip/tilt-removed variance", s.tiptilt_removed, vk.variance_tiptilt_removed(kD));
  report("piston-removed variance", s.piston_removed, vk.variance_piston_removed(kD));
  for (int lag : {1, 4}) {
    char name[64];
    std::snprintf(name, sizeof name, "D_x(%d px)", lag);
    EXPECT_LT(std::abs(report(name, s.dx(lag), vk.structure_function(lag * delta))), 0.05) << name;
  }
  for (int lag : {4, 16, 32}) {
    char name[64];
    std::snprintf(name, sizeof name, "D_y(%d px)", lag);
    EXPECT_LT(std::abs(report(name, s.dy(lag), vk.structure_function(lag * delta))), 0.05) << name;
  }
  report("D_x(32 px)", s.dx(32), vk.structure_function(32 * delta));
  const double deficit = report("D_x(120 px)", s.dx(120), vk.structure_function(120 * delta));
  EXPECT_LT(deficit, -0.10);
}

}  // namespace
}  // namespace sapps
