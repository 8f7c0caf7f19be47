// InfiniteScreenModel / InfiniteScreen: model identities, exact shifts, determinism, replay,
// interpolation accuracy, input errors. Static generator determinism too.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

#include "core/error.hpp"
#include "core/npy.hpp"
#include "optics/infinite_screen.hpp"
#include "optics/static_screen.hpp"
#include "optics/von_karman.hpp"

namespace sapps {
namespace {

constexpr double kL0 = 10.0;
const ShiftInterpolation kAllModes[] = {ShiftInterpolation::spline5, ShiftInterpolation::cubic, ShiftInterpolation::linear};

// Shared fixtures: building them once keeps the suite fast.
struct ScreenSetup {
  Grid grid = Grid::symmetric(240, 0.5);
  StaticScreenGenerator gen{grid, kL0};
  InfiniteScreenModel model{grid, kL0, 0};
};
const ScreenSetup& screen_setup() {
  static const ScreenSetup s;
  return s;
}

template <class Real>
std::vector<Real> copy_phase(InfiniteScreen<Real>& s) {
  const int n = s.model().n();
  return std::vector<Real>(s.phase(), s.phase() + size_t(n) * n);
}

TEST(InfiniteScreenModel, OperatorsSatisfyTheConditionalCovarianceIdentities) {
  const Grid grid = Grid::symmetric(48, 0.1);
  const InfiniteScreenModel model(grid, kL0, 3);
  const int n = grid.n, nz = 3 * n;
  const VonKarman unit(1.0, kL0);
  std::vector<int> zx(nz), zy(nz);
  for (int i = 0; i < n; ++i) {
    zx[i] = n - 1, zy[i] = i;
    zx[n + i] = n - 2, zy[n + i] = i;
    zx[2 * n + i] = model.extra_column()[i], zy[2 * n + i] = i;
    EXPECT_GE(model.extra_column()[i], 0);
    EXPECT_LE(model.extra_column()[i], n - 3);
  }
  auto cov = [&](int x0, int y0, int x1, int y1) { return unit.covariance(grid.delta * std::hypot(x0 - x1, y0 - y1)); };
  Eigen::MatrixXd Czz(nz, nz), Cxz(n, nz), Cxx(n, n);
  for (int p = 0; p < nz; ++p)
    for (int q = 0; q < nz; ++q) Czz(p, q) = cov(zx[p], zy[p], zx[q], zy[q]);
  for (int i = 0; i < n; ++i)
    for (int q = 0; q < nz; ++q) Cxz(i, q) = cov(n, i, zx[q], zy[q]);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) Cxx(i, j) = cov(n, i, n, j);
  // Cov(new, z) = A C_zz = C_xz and Var(new) = A C_zx + B Bᵀ = C_xx.
  EXPECT_LT((model.A() * Czz - Cxz).norm() / Cxz.norm(), 1e-12);
  const Eigen::MatrixXd innovation = Cxx - model.A() * Cxz.transpose();
  EXPECT_LT((model.B() * model.B().transpose() - innovation).norm() / innovation.norm(), 1e-7);
  EXPECT_EQ(model.B().triangularView<Eigen::StrictlyUpper>().toDenseMatrix().norm(), 0.0);
  EXPECT_GT(model.min_innovation_eigenvalue(), 0.0);
  EXPECT_EQ((model.A_as<float>() - model.A().cast<float>()).norm(), 0.0f);

  // The stencil is a deterministic function of the seed.
  const InfiniteScreenModel same(grid, kL0, 3), other(grid, kL0, 4);
  EXPECT_EQ(same.extra_column(), model.extra_column());
  EXPECT_NE(other.extra_column(), model.extra_column());
  EXPECT_EQ((same.A() - model.A()).norm(), 0.0);
}

TEST(InfiniteScreenModel, ReferenceStencilDistancesAreGeometric) {
  // d = Geometric(0.5) + 1 >= 2: half of the rows at distance 2 (column n-3).
  const InfiniteScreenModel& m = screen_setup().model;
  int at2 = 0;
  for (int c : m.extra_column()) at2 += (c == m.n() - 3);
  EXPECT_NEAR(at2 / double(m.n()), 0.5, 0.1);
}

template <class Real>
void check_one_pixel_shift(ShiftInterpolation mode) {
  const ScreenSetup& s = screen_setup();
  const int n = s.grid.n;
  InfiniteScreen<Real> screen(s.model, s.gen, 0.0631542, mode);
  Rng rng(5);
  screen.reset(rng);
  for (int step = 0; step < 3; ++step) {
    const std::vector<Real> old = copy_phase(screen);
    screen.advance(s.grid.delta, rng);
    EXPECT_EQ(screen.subpixel_shift(), 0.0);
    EXPECT_EQ(screen.extruded_columns(), step + 1);
    const Real* now = screen.phase();
    int mismatches = 0;
    for (int iy = 0; iy < n; ++iy)
      for (int ix = 0; ix + 1 < n; ++ix) mismatches += now[iy * n + ix] != old[iy * n + ix + 1];
    EXPECT_EQ(mismatches, 0) << "step " << step;
  }
  // The same through set_time with v·Δt = δ.
  const std::vector<Real> old = copy_phase(screen);
  screen.set_time(1.0, s.grid.delta, rng);
  const Real* now = screen.phase();
  int mismatches = 0;
  for (int iy = 0; iy < n; ++iy)
    for (int ix = 0; ix + 1 < n; ++ix) mismatches += now[iy * n + ix] != old[iy * n + ix + 1];
  EXPECT_EQ(mismatches, 0);
}

TEST(InfiniteScreen, AdvancingOnePixelShiftsExactly) {
  for (ShiftInterpolation mode : kAllModes) {
    check_one_pixel_shift<float>(mode);
    check_one_pixel_shift<double>(mode);
  }
}

template <class Real>
void check_zero_shift(ShiftInterpolation mode) {
  const ScreenSetup& s = screen_setup();
  const int n = s.grid.n;
  InfiniteScreen<Real> screen(s.model, s.gen, 0.1, mode);
  Rng rng(9);
  screen.reset(rng);
  std::vector<Real> stored(size_t(n) * n);
  auto expect_phase_is_stored = [&](const char* when) {
    screen.stored_screen(stored.data());
    EXPECT_EQ(std::memcmp(screen.phase(), stored.data(), stored.size() * sizeof(Real)), 0) << when;
  };
  expect_phase_is_stored("after reset");
  screen.advance(0.0, rng);
  expect_phase_is_stored("after advance(0)");
  screen.set_time(0.5, 0.0, rng);  // the reference also 'shifts' at v = 0: a zero shift
  expect_phase_is_stored("after set_time at v = 0");
  screen.advance(3 * s.grid.delta, rng);  // whole pixels: zero remainder
  EXPECT_EQ(screen.subpixel_shift(), 0.0);
  expect_phase_is_stored("after 3 whole pixels");
  // Continuity: a shift of 1e-9 px changes the phase by ~1e-9 of its local slope only.
  screen.advance(1e-9 * s.grid.delta, rng);
  screen.stored_screen(stored.data());
  const Real* p = screen.phase();
  double worst = 0;
  for (size_t i = 0; i < stored.size(); ++i) worst = std::max(worst, std::abs(double(p[i]) - double(stored[i])));
  EXPECT_LT(worst, sizeof(Real) == 4 ? 2e-4 : 1e-9);
}

TEST(InfiniteScreen, ZeroShiftLeavesTheScreenUnchangedForEveryInterpolation) {
  for (ShiftInterpolation mode : kAllModes) {
    check_zero_shift<float>(mode);
    check_zero_shift<double>(mode);
  }
}

TEST(InfiniteScreen, RoundsHalfToEvenAndKeepsTheRemainder) {
  const ScreenSetup& s = screen_setup();
  InfiniteScreen<double> screen(s.model, s.gen, 0.1);
  Rng rng(1);
  screen.reset(rng);
  screen.advance(0.5 * s.grid.delta, rng);  // round(0.5) = 0
  EXPECT_EQ(screen.extruded_columns(), 0);
  EXPECT_DOUBLE_EQ(screen.subpixel_shift(), 0.5);
  screen.advance(s.grid.delta, rng);  // round(1.5) = 2
  EXPECT_EQ(screen.extruded_columns(), 2);
  EXPECT_DOUBLE_EQ(screen.subpixel_shift(), -0.5);
  screen.advance(0.3 * s.grid.delta, rng);  // 1.8 -> 2
  EXPECT_EQ(screen.extruded_columns(), 2);
  EXPECT_NEAR(screen.subpixel_shift(), -0.2, 1e-12);
  EXPECT_NEAR(screen.distance(), 1.8 * s.grid.delta, 1e-15);
}

template <class Real>
std::vector<Real> run_screen(uint64_t seed, ShiftInterpolation mode, int steps, double step_px) {
  const ScreenSetup& s = screen_setup();
  InfiniteScreen<Real> screen(s.model, s.gen, 0.0631542, mode);
  Rng rng(seed);
  screen.reset(rng);
  for (int k = 0; k < steps; ++k) screen.set_time((k + 1) * 1e-4, step_px * s.grid.delta / 1e-4, rng);
  return copy_phase(screen);
}

TEST(Determinism, SameSeedSameScreens) {
  const ScreenSetup& s = screen_setup();
  std::vector<double> a(s.grid.size()), b(s.grid.size());
  Rng r1(42), r2(42), r3(43);
  s.gen.generate(r1, 0.1, a.data());
  s.gen.generate(r2, 0.1, b.data());
  EXPECT_EQ(a, b);
  s.gen.generate(r3, 0.1, b.data());
  EXPECT_NE(a, b);

  for (ShiftInterpolation mode : kAllModes) {
    EXPECT_EQ(run_screen<float>(7, mode, 40, 2.4), run_screen<float>(7, mode, 40, 2.4));
    EXPECT_EQ(run_screen<double>(7, mode, 40, 2.4), run_screen<double>(7, mode, 40, 2.4));
    EXPECT_NE(run_screen<float>(7, mode, 40, 2.4), run_screen<float>(8, mode, 40, 2.4));
  }
  // The screen depends on the distance moved, not on how it was split into steps.
  InfiniteScreen<double> x(s.model, s.gen, 0.1), y(s.model, s.gen, 0.1);
  Rng rx(3), ry(3);
  x.reset(rx);
  y.reset(ry);
  x.advance(4 * s.grid.delta, rx);
  for (int k = 0; k < 4; ++k) y.advance(s.grid.delta, ry);
  EXPECT_EQ(copy_phase(x), copy_phase(y));
}

TEST(InfiniteScreen, FloatFollowsDouble) {
  // Same random stream, same operators rounded to float: the paths stay close while extruding.
  std::vector<double> d = run_screen<double>(11, ShiftInterpolation::spline5, 100, 2.4);
  std::vector<float> f = run_screen<float>(11, ShiftInterpolation::spline5, 100, 2.4);
  double worst = 0, rms = 0;
  for (size_t i = 0; i < d.size(); ++i) {
    worst = std::max(worst, std::abs(d[i] - f[i]));
    rms += d[i] * d[i];
  }
  rms = std::sqrt(rms / d.size());
  EXPECT_LT(worst, 1e-4 * rms);
}

TEST(InfiniteScreen, ReplaysAFixedScreenAndExtrudesBeyondIt) {
  const ScreenSetup& s = screen_setup();
  const NpyArray fixture = load_npy(std::string(SAPPS_TEST_DATA) + "/ao-reference/screen_101.npy");
  ASSERT_EQ(fixture.shape, (std::vector<int64_t>{240, 240}));
  const int n = 240;
  InfiniteScreen<double> screen(s.model, s.gen, 0.0631542, fixture.data.data());
  EXPECT_EQ(std::memcmp(screen.phase(), fixture.data.data(), fixture.data.size() * sizeof(double)), 0);
  InfiniteScreen<float> as_float(s.model, s.gen, 0.0631542, fixture.data.data(), ShiftInterpolation::cubic);
  for (size_t i = 0; i < fixture.data.size(); i += 997) EXPECT_EQ(as_float.phase()[i], float(fixture.data[i]));
  Rng rng(2);
  screen.advance(s.grid.delta, rng);
  const double* p = screen.phase();
  int mismatches = 0;
  for (int iy = 0; iy < n; ++iy)
    for (int ix = 0; ix + 1 < n; ++ix) mismatches += p[iy * n + ix] != fixture.data[iy * n + ix + 1];
  EXPECT_EQ(mismatches, 0);
  // The new column continues the screen: its mean squared step from the previous column is of the
  // order of the theory's D(δ) (a single column: loose bound).
  double d2 = 0;
  for (int iy = 0; iy < n; ++iy) d2 += std::pow(p[iy * n + n - 1] - p[iy * n + n - 2], 2);
  const double theory = VonKarman(0.0631542, kL0).structure_function(s.grid.delta);
  EXPECT_GT(d2 / n, 0.5 * theory);
  EXPECT_LT(d2 / n, 2.0 * theory);
}

// --- interpolation accuracy ------------------------------------------------------------------

// Quintic B-spline β5(x) by its truncated-power definition (independent of the code under test).
double bspline5(double x) {
  double s = 0;
  const double binom[7] = {1, 6, 15, 20, 15, 6, 1};
  for (int k = 0; k <= 6; ++k) {
    const double t = x + 3 - k;
    if (t > 0) s += ((k % 2) ? -1 : 1) * binom[k] * t * t * t * t * t;
  }
  return s / 120;
}

// scipy.ndimage semantics of shift-by-f with order 5, mode 'nearest', by a dense solve: pad the row
// by 12 edge values, find coefficients c with Σ_d β5(d) c[mirror(i+d)] = p[i] (whole-sample mirror
// extension), evaluate Σ_k c[mirror(k)] β5(u - k) at u = j + 12 + f.
std::vector<double> reference_spline_shift(const std::vector<double>& screen, int n, double f) {
  const int pad = 12, m = n + 2 * pad;
  auto mirror = [m](int k) { return k < 0 ? -k : (k > m - 1 ? 2 * (m - 1) - k : k); };
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(m, m);
  for (int i = 0; i < m; ++i)
    for (int d = -2; d <= 2; ++d) M(i, mirror(i + d)) += bspline5(d);
  Eigen::MatrixXd P(m, n);
  for (int iy = 0; iy < n; ++iy)
    for (int i = 0; i < m; ++i) P(i, iy) = screen[iy * n + std::clamp(i - pad, 0, n - 1)];
  const Eigen::MatrixXd C = M.partialPivLu().solve(P);
  std::vector<double> out(size_t(n) * n);
  for (int iy = 0; iy < n; ++iy)
    for (int j = 0; j < n; ++j) {
      const double u = j + pad + f;
      double v = 0;
      for (int k = int(std::floor(u)) - 3; k <= int(std::floor(u)) + 3; ++k) v += C(mirror(k), iy) * bspline5(u - k);
      out[iy * n + j] = v;
    }
  return out;
}

TEST(ShiftInterpolation, Spline5MatchesAnIndependentDenseSolve) {
  const ScreenSetup& s = screen_setup();
  const int n = 240;
  InfiniteScreen<double> screen(s.model, s.gen, 0.0631542, ShiftInterpolation::spline5);
  std::vector<double> stored(size_t(n) * n);
  // advance 0.3 -> f = 0.3; 0.55 -> one column and f = -0.45; 0.5 -> round half to even, f = +0.5.
  const double moves[] = {0.3, 0.55, 0.5}, shifts[] = {0.3, -0.45, 0.5};
  for (int k = 0; k < 3; ++k) {
    Rng rng(4);
    screen.reset(rng);
    screen.advance(moves[k] * s.grid.delta, rng);
    ASSERT_NEAR(screen.subpixel_shift(), shifts[k], 1e-9);
    screen.stored_screen(stored.data());
    double scale = 0;
    for (double v : stored) scale = std::max(scale, std::abs(v));
    const std::vector<double> ref = reference_spline_shift(stored, n, screen.subpixel_shift());
    const double* p = screen.phase();
    double worst = 0;
    for (size_t i = 0; i < ref.size(); ++i) worst = std::max(worst, std::abs(p[i] - ref[i]));
    EXPECT_LT(worst, 1e-12 * scale) << "f = " << shifts[k];
  }
}

// While the screen moves, spline5 refilters only both ends of its coefficient rows (the rest moved
// with the content). After hundreds of such updates the shifted phase must still be the dense
// solve's on the stored screen, and equal (to rounding) the one filtered from scratch.
template <class Real>
void check_incremental_spline(double step_px, int steps) {
  const ScreenSetup& s = screen_setup();
  const int n = 240;
  InfiniteScreen<Real> moving(s.model, s.gen, 0.0631542, ShiftInterpolation::spline5);
  Rng rng(21);
  moving.reset(rng);
  for (int k = 0; k < steps; ++k) {
    moving.advance(step_px * s.grid.delta, rng);
    (void)moving.phase();  // the coefficients follow step by step
  }
  ASSERT_GT(moving.subpixel_shift(), 0.1);
  std::vector<Real> stored(size_t(n) * n);
  moving.stored_screen(stored.data());
  std::vector<double> stored_d(stored.begin(), stored.end());
  double scale = 0;
  for (double v : stored_d) scale = std::max(scale, std::abs(v));
  // From scratch: the same stored screen, shifted by the same remainder.
  InfiniteScreen<Real> fresh(s.model, s.gen, 0.0631542, stored_d.data(), ShiftInterpolation::spline5);
  Rng unused(0);
  const double f = moving.subpixel_shift();
  fresh.advance(f * s.grid.delta, unused);
  const std::vector<double> ref = reference_spline_shift(stored_d, n, f);
  const Real* p = moving.phase();
  double worst_ref = 0, worst_fresh = 0;
  for (size_t i = 0; i < ref.size(); ++i) worst_ref = std::max(worst_ref, std::abs(double(p[i]) - ref[i]));
  ASSERT_NEAR(fresh.subpixel_shift(), f, 1e-12);
  ASSERT_EQ(fresh.extruded_columns(), 0);
  const Real* q = fresh.phase();
  for (size_t i = 0; i < ref.size(); ++i) worst_fresh = std::max(worst_fresh, std::abs(double(p[i]) - double(q[i])));
  // Double: the dense solve's 1e-12. Float: the coefficients carry float rounding (~1e-7).
  std::printf("  spline5 after %d steps of %.2f px (%s): vs dense solve %.2e, vs from scratch %.2e (of %.2f)\n", steps,
              step_px, sizeof(Real) == 8 ? "double" : "float", worst_ref, worst_fresh, scale);
  EXPECT_LT(worst_ref, (sizeof(Real) == 8 ? 1e-12 : 2e-6) * scale) << "step " << step_px;
  EXPECT_LT(worst_fresh, (sizeof(Real) == 8 ? 1e-13 : 2e-6) * scale) << "step " << step_px;
}

TEST(ShiftInterpolation, Spline5StaysExactWhileTheScreenMoves) {
  for (double step : {0.24, 2.4, 7.3}) {
    check_incremental_spline<double>(step, 401);  // remainders 0.24, 0.4, 0.3 px
    check_incremental_spline<float>(step, 401);
  }
}

// Polynomial rows: each interpolator reproduces the polynomials of its order in the interior.
TEST(ShiftInterpolation, ReproducesPolynomialsOfItsOrder) {
  const ScreenSetup& s = screen_setup();
  const int n = 240;
  auto poly = [](double u, int degree) {
    const double c[6] = {0.3, -1.1, 0.7, 0.45, -0.2, 0.35};
    double v = 0;
    for (int k = degree; k >= 0; --k) v = v * u + c[k];
    return v;
  };
  const struct {
    ShiftInterpolation mode;
    int degree;
    int margin;  // interior pixels to skip at each end ('nearest' edges)
  } cases[] = {{ShiftInterpolation::linear, 1, 1}, {ShiftInterpolation::cubic, 2, 2}, {ShiftInterpolation::spline5, 5, 60}};
  for (const auto& c : cases) {
    std::vector<double> screen(size_t(n) * n);
    for (int iy = 0; iy < n; ++iy)
      for (int ix = 0; ix < n; ++ix) screen[iy * n + ix] = poly((ix - 119.5) / 120.0, c.degree) * (1 + 0.01 * iy);
    InfiniteScreen<double> st(s.model, s.gen, 0.1, c.mode);
    st.set_screen(screen.data());
    Rng rng(0);
    st.advance(0.37 * s.grid.delta, rng);
    const double f = st.subpixel_shift();
    ASSERT_NEAR(f, 0.37, 1e-12);
    const double* p = st.phase();
    double worst = 0;
    for (int iy = 0; iy < n; ++iy)
      for (int ix = c.margin; ix < n - c.margin; ++ix)
        worst = std::max(worst, std::abs(p[iy * n + ix] - poly((ix + f - 119.5) / 120.0, c.degree) * (1 + 0.01 * iy)));
    EXPECT_LT(worst, 1e-10) << "mode " << int(c.mode);
    // One degree more is not reproduced (the test can fail).
    if (c.mode != ShiftInterpolation::spline5) {
      for (int iy = 0; iy < n; ++iy)
        for (int ix = 0; ix < n; ++ix) screen[iy * n + ix] = poly((ix - 119.5) / 120.0, c.degree + 1);
      st.set_screen(screen.data());
      st.advance(0.37 * s.grid.delta, rng);
      double err = 0;
      for (int ix = c.margin; ix < n - c.margin; ++ix)
        err = std::max(err, std::abs(st.phase()[ix] - poly((ix + st.subpixel_shift() - 119.5) / 120.0, c.degree + 1)));
      EXPECT_GT(err, 1e-9) << "mode " << int(c.mode);
    }
  }
}

// --- errors ----------------------------------------------------------------------------------

TEST(InfiniteScreen, RejectsBadInput) {
  const ScreenSetup& s = screen_setup();
  EXPECT_THROW(InfiniteScreen<float>(s.model, s.gen, 0.0), InputError);
  EXPECT_THROW(InfiniteScreen<float>(s.model, s.gen, std::nan("")), InputError);
  const Grid small = Grid::symmetric(48, 0.1);
  const InfiniteScreenModel small_model(small, kL0);
  EXPECT_THROW(InfiniteScreen<float>(small_model, s.gen, 0.1), InputError);
  const InfiniteScreenModel other_l0(small, 20.0);
  const StaticScreenGenerator small_gen(small, kL0);
  EXPECT_THROW(InfiniteScreen<float>(other_l0, small_gen, 0.1), InputError);
  EXPECT_THROW(InfiniteScreenModel(Grid::symmetric(3, 0.1), kL0), InputError);
  EXPECT_THROW(InfiniteScreenModel(small, -1.0), InputError);
  EXPECT_THROW(InfiniteScreenModel(small, kL0, 0, 0.0), InputError);
  EXPECT_THROW(StaticScreenGenerator(small, kL0, 0), InputError);

  InfiniteScreen<double> screen(s.model, s.gen, 0.1);
  Rng rng(0);
  EXPECT_THROW(screen.advance(-1e-6, rng), InputError);
  EXPECT_THROW(screen.advance(INFINITY, rng), InputError);
  screen.set_time(1.0, 5.0, rng);
  EXPECT_THROW(screen.set_time(0.5, 5.0, rng), InputError);  // backwards
  EXPECT_THROW(screen.set_time(2.0, -5.0, rng), InputError);
  EXPECT_THROW(screen.set_screen(nullptr), InputError);
  std::vector<double> out(s.grid.size());
  EXPECT_THROW(s.gen.generate(rng, -0.1, out.data()), InputError);
}

}  // namespace
}  // namespace sapps
