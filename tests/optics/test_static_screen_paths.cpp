// StaticScreenGenerator, white box: both evaluation paths rebuilt from the same normal stream.
// - generate_pair: the complex FFT and the full grid-2 matrix product E·M·Eᵀ (the evaluation the
//   factorised X·(Y·M·Yᵀ)·Xᵀ replaced): equal to rounding.
// - generate: the Hermitian half spectrum summed directly (no FFT) plus E·M·Eᵀ.
#include <gtest/gtest.h>

#include <fftw3.h>

#include <cmath>
#include <complex>
#include <vector>

#include <Eigen/Dense>

#include "core/rng.hpp"
#include "optics/static_screen.hpp"
#include "optics/von_karman.hpp"

namespace sapps {
namespace {

constexpr double kL0 = 10.0;

// The method's definitions (static_screen.hpp), for r0 = 1 m.
struct Method {
  int n, nh, q;
  double df, df2;
  std::vector<double> high;  // a_k, FFTW order [py*n + px]
  struct Low {
    int kx, ky;
    double w;
  };
  std::vector<Low> low;  // quadrant modes in the generator's order (ky outer, kx inner)
  Eigen::MatrixXd E;     // n × 2nh: cos | sin

  Method(const Grid& grid, int oversampling) : n(grid.n), nh(grid.n / 2), q(oversampling) {
    const VonKarman unit(1.0, kL0);
    df = 1.0 / (n * grid.delta);
    df2 = df / q;
    auto fi = [this](int p) { return p < (n + 1) / 2 ? p : p - n; };
    high.assign(size_t(n) * n, 0.0);
    for (int py = 0; py < n; ++py)
      for (int px = 0; px < n; ++px) {
        const int64_t k2 = int64_t(fi(px)) * fi(px) + int64_t(fi(py)) * fi(py);
        if (int64_t(q) * q * k2 >= int64_t(nh) * nh) high[size_t(py) * n + px] = std::sqrt(unit.psd(df * std::sqrt(double(k2))) * df * df);
      }
    for (int ky = 0; ky < nh; ++ky)
      for (int kx = 0; kx < nh; ++kx) {
        const int64_t k2 = int64_t(kx) * kx + int64_t(ky) * ky;
        if (k2 == 0 || k2 >= int64_t(nh) * nh) continue;
        const int mult = (kx > 0 ? 2 : 1) * (ky > 0 ? 2 : 1);
        low.push_back({kx, ky, std::sqrt(mult * unit.psd(df2 * std::sqrt(double(k2))) * df2 * df2)});
      }
    E.resize(n, 2 * nh);
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < nh; ++k) {
        const double arg = 2.0 * M_PI * k * df2 * grid.coord(j);
        E(j, k) = std::cos(arg);
        E(j, nh + k) = std::sin(arg);
      }
  }

  // E·M·Eᵀ (row-major n×n) for the next 4·|low| normals of rng, at scale r0^(-5/6).
  std::vector<double> low_part(Rng& rng, double scale) const {
    std::vector<double> z(4 * low.size());
    fill_standard_normal(rng, z.data(), z.size());
    Eigen::MatrixXd M = Eigen::MatrixXd::Zero(2 * nh, 2 * nh);
    for (size_t i = 0; i < low.size(); ++i) {
      const double w = low[i].w * scale;
      M(low[i].ky, low[i].kx) = w * z[4 * i];
      M(low[i].ky, nh + low[i].kx) = w * z[4 * i + 1];
      M(nh + low[i].ky, low[i].kx) = w * z[4 * i + 2];
      M(nh + low[i].ky, nh + low[i].kx) = w * z[4 * i + 3];
    }
    const Eigen::MatrixXd S = E * M * E.transpose();  // S(iy, ix)
    std::vector<double> out(size_t(n) * n);
    for (int iy = 0; iy < n; ++iy)
      for (int ix = 0; ix < n; ++ix) out[size_t(iy) * n + ix] = S(iy, ix);
    return out;
  }
};

double max_abs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

TEST(StaticScreenPaths, PairEqualsTheComplexFftAndTheFullGrid2Product) {
  const Grid grid = Grid::symmetric(240, 0.5);
  const StaticScreenGenerator gen(grid, kL0);
  EXPECT_EQ(gen.low_rank(), 39);  // of 240: the point of the factorisation at this size
  EXPECT_LT(gen.low_rank_residual(), 1e-14);
  const Method m(grid, 16);
  const int n = grid.n;
  const size_t nn = size_t(n) * n;
  const double r0 = 0.0631542, scale = std::pow(r0, -5.0 / 6.0);

  std::vector<double> a(nn), b(nn);
  Rng rng(31), replay(31);
  gen.generate_pair(rng, r0, a.data(), b.data());

  // Replay: 2n² normals weighted by a_k, complex backward FFT; then grid 2 for a, then for b.
  fftw_complex* spec = fftw_alloc_complex(nn);
  fftw_plan plan = fftw_plan_dft_2d(n, n, spec, spec, FFTW_BACKWARD, FFTW_ESTIMATE);
  std::vector<double> g(2 * nn);
  fill_standard_normal(replay, g.data(), g.size());
  for (size_t p = 0; p < nn; ++p) {
    spec[p][0] = g[2 * p] * (m.high[p] * scale);
    spec[p][1] = g[2 * p + 1] * (m.high[p] * scale);
  }
  fftw_execute(plan);
  const std::vector<double> low_a = m.low_part(replay, scale), low_b = m.low_part(replay, scale);
  std::vector<double> ref_a(nn), ref_b(nn);
  for (size_t p = 0; p < nn; ++p) ref_a[p] = spec[p][0] + low_a[p], ref_b[p] = spec[p][1] + low_b[p];
  fftw_destroy_plan(plan);
  fftw_free(spec);

  double da = 0, db = 0;
  for (size_t p = 0; p < nn; ++p) da = std::max(da, std::abs(a[p] - ref_a[p])), db = std::max(db, std::abs(b[p] - ref_b[p]));
  // The factorisation changes grid 2 by ~1e-15 of its size; everything else is the same arithmetic.
  EXPECT_LT(da, 1e-13 * max_abs(ref_a));
  EXPECT_LT(db, 1e-13 * max_abs(ref_b));
  EXPECT_GT(max_abs(low_a), 0.1 * max_abs(ref_a));  // grid 2 is a large part of the screen
  // Both consumed the same normals.
  EXPECT_EQ(rng.next_u64(), replay.next_u64());
}

void check_single_screen(int n, double delta, int oversampling) {
  SCOPED_TRACE("n = " + std::to_string(n));
  const Grid grid = Grid::symmetric(n, delta);
  const StaticScreenGenerator gen(grid, kL0, oversampling);
  const Method m(grid, oversampling);
  const size_t nn = size_t(n) * n;
  const int h = n / 2 + 1;
  const double r0 = 0.1, scale = std::pow(r0, -5.0 / 6.0);

  std::vector<double> s(nn);
  Rng rng(8), replay(8);
  gen.generate(rng, r0, s.data());

  // Half spectrum H (n × h): entry (py, px) stands for the pair {k, -k}: a (g + i g')/√2, real a·g
  // where k = -k, and in the columns that are their own mirror the entry with py > n-py is the
  // conjugate of its mirror's. Summed directly with the Hermitian completion of the other columns.
  std::vector<double> g(2 * size_t(n) * h);
  fill_standard_normal(replay, g.data(), g.size());
  std::vector<std::complex<double>> H(size_t(n) * h);
  for (int py = 0; py < n; ++py)
    for (int px = 0; px < h; ++px) {
      const double a = m.high[size_t(py) * n + px] * scale;
      const size_t i = size_t(py) * h + px;
      const bool column_self = (n - px) % n == px;
      const int my = (n - py) % n;
      if (!column_self || py < my)
        H[i] = {a * g[2 * i] / std::sqrt(2.0), a * g[2 * i + 1] / std::sqrt(2.0)};
      else if (py == my)
        H[i] = {a * g[2 * i], 0.0};
    }
  for (int py = 0; py < n; ++py)
    for (int px = 0; px < h; ++px)
      if ((n - px) % n == px && py > (n - py) % n) H[size_t(py) * h + px] = std::conj(H[size_t((n - py) % n) * h + px]);
  auto full = [&](int py, int px) {
    return px < h ? H[size_t(py) * h + px] : std::conj(H[size_t((n - py) % n) * h + (n - px)]);
  };
  const std::vector<double> low = m.low_part(replay, scale);
  double worst = 0, worst_imag = 0, scale_s = 0;
  for (int iy = 0; iy < n; ++iy)
    for (int ix = 0; ix < n; ++ix) {
      std::complex<double> v = 0;
      for (int py = 0; py < n; ++py)
        for (int px = 0; px < n; ++px) v += full(py, px) * std::polar(1.0, 2.0 * M_PI * double(px * ix + py * iy) / n);
      const double ref = v.real() + low[size_t(iy) * n + ix];
      worst = std::max(worst, std::abs(s[size_t(iy) * n + ix] - ref));
      worst_imag = std::max(worst_imag, std::abs(v.imag()));
      scale_s = std::max(scale_s, std::abs(ref));
    }
  EXPECT_LT(worst, 1e-12 * scale_s);
  EXPECT_LT(worst_imag, 1e-12 * scale_s);  // the completed spectrum is Hermitian
  EXPECT_EQ(rng.next_u64(), replay.next_u64());
}

TEST(StaticScreenPaths, SingleScreenEqualsADirectHermitianSum) {
  check_single_screen(16, 0.05, 4);
  check_single_screen(15, 0.05, 4);  // odd: no Nyquist column or row
  check_single_screen(24, 0.02, 16);
}

TEST(StaticScreenPaths, FloatFollowsDouble) {
  // Same normals (float is the rounded double), float arithmetic: close to float rounding.
  const Grid grid = Grid::symmetric(240, 0.5);
  const StaticScreenGenerator gen(grid, kL0);
  const size_t nn = grid.size();
  std::vector<double> d(nn), da(nn), db(nn);
  std::vector<float> f(nn), fa(nn), fb(nn);
  Rng r1(4), r2(4), r3(5), r4(5);
  gen.generate(r1, 0.1, d.data());
  gen.generate(r2, 0.1, f.data());
  gen.generate_pair(r3, 0.1, da.data(), db.data());
  gen.generate_pair(r4, 0.1, fa.data(), fb.data());
  auto check = [](const std::vector<double>& x, const std::vector<float>& y) {
    double worst = 0, rms = 0;
    for (size_t i = 0; i < x.size(); ++i) worst = std::max(worst, std::abs(x[i] - y[i])), rms += x[i] * x[i];
    rms = std::sqrt(rms / x.size());
    EXPECT_GT(rms, 1.0);
    EXPECT_LT(worst, 1e-5 * rms);
  };
  check(d, f);
  check(da, fa);
  check(db, fb);
}

}  // namespace
}  // namespace sapps
