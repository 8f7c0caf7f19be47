#pragma once
// The kernels of InfiniteScreen's step (included by optics/infinite_screen.cpp only): the extrusion's
// panel products (register-blocked FMA over the model's panel layout), the sub-pixel shift's column
// to row passes, the shift weights (quintic B-spline, Keys cubic) and scipy's quintic B-spline
// prefilter over a window of columns.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <type_traits>

#include "core/simd.hpp"
#include "optics/infinite_screen.hpp"

namespace sapps::screen_kernels {

// ---------------------------------------------------------------------------------------------
// Extrusion: acc[g][q][0..R) += Σ_{c < cols} block_g[c·R .. c·R + R) · x_q[c] for G row panels
// (blocks of the model's panel layout, R = panel_rows) and Q vectors, the accumulators held in
// registers over the whole block. Every accumulator element sees its terms in increasing c
// whatever G and Q, so a column's value does not depend on how extrusions are grouped. G panels
// at once give the Q = 1 products enough independent chains to hide the FMA latency.
template <class Real, int Q, int G>
void panel_fma(const Real* const* block, int cols, const Real* const* x, Real* const (*acc)[Q]) {
  constexpr int R = InfiniteScreenModel::panel_rows<Real>();
#if defined(__AVX__) && defined(__FMA__)
  using S = Simd<Real>;
  constexpr int NV = R / S::kWidth;
  typename S::V a[G][Q][NV];
  for (int g = 0; g < G; ++g)
    for (int q = 0; q < Q; ++q)
      for (int v = 0; v < NV; ++v) a[g][q][v] = S::load(acc[g][q] + v * S::kWidth);
  for (int c = 0; c < cols; ++c) {
    typename S::V xb[Q];
    for (int q = 0; q < Q; ++q) xb[q] = S::broadcast(x[q] + c);
    for (int g = 0; g < G; ++g) {
      const Real* m = block[g] + size_t(c) * R;
      for (int v = 0; v < NV; ++v) {
        const typename S::V mv = S::load(m + v * S::kWidth);
        for (int q = 0; q < Q; ++q) a[g][q][v] = S::fma(mv, xb[q], a[g][q][v]);
      }
    }
  }
  for (int g = 0; g < G; ++g)
    for (int q = 0; q < Q; ++q)
      for (int v = 0; v < NV; ++v) S::store(acc[g][q] + v * S::kWidth, a[g][q][v]);
#else
  for (int g = 0; g < G; ++g)
    for (int c = 0; c < cols; ++c)
      for (int q = 0; q < Q; ++q)
        for (int r = 0; r < R; ++r) acc[g][q][r] = std::fma(block[g][size_t(c) * R + r], x[q][c], acc[g][q][r]);
#endif
}

// The same block of every panel p (its start: first(p)) with one vector, G = 3 panels at a time,
// from the last panel down when `backwards` (the panels a sweep read last are still cached).
template <class Real, class First>
void all_panels_fma(int panels, int cols, First first, const Real* x, Real* acc, bool backwards = false) {
  constexpr int R = InfiniteScreenModel::panel_rows<Real>();
  const Real* xs[1] = {x};
  auto panel = [&](int i) { return backwards ? panels - 1 - i : i; };
  int i = 0;
  for (; i + 3 <= panels; i += 3) {
    const int p0 = panel(i), p1 = panel(i + 1), p2 = panel(i + 2);
    const Real* b[3] = {first(p0), first(p1), first(p2)};
    Real* const a[3][1] = {{acc + size_t(p0) * R}, {acc + size_t(p1) * R}, {acc + size_t(p2) * R}};
    panel_fma<Real, 1, 3>(b, cols, xs, a);
  }
  for (; i < panels; ++i) {
    const int p = panel(i);
    const Real* b[1] = {first(p)};
    Real* const a[1][1] = {{acc + size_t(p) * R}};
    panel_fma<Real, 1, 1>(b, cols, xs, a);
  }
}

// One panel, Q vectors (Q = 1..3 at run time).
template <class Real>
void panel_fma_q(const Real* block, int cols, int q, const Real* const* x, Real* const* acc) {
  const Real* b[1] = {block};
  switch (q) {
    case 1: {
      Real* const a[1][1] = {{acc[0]}};
      panel_fma<Real, 1, 1>(b, cols, x, a);
      break;
    }
    case 2: {
      Real* const a[1][2] = {{acc[0], acc[1]}};
      panel_fma<Real, 2, 1>(b, cols, x, a);
      break;
    }
    default: {
      Real* const a[1][3] = {{acc[0], acc[1], acc[2]}};
      panel_fma<Real, 3, 1>(b, cols, x, a);
      break;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Shifts: out[iy*n + j] = Σ_{t<T} w[t] · cols[j + t][iy] for j, iy in [0, n), from column
// pointers (column-major in, row-major out; cols has n + T - 1 entries). T = 1 with w = {1} is a
// transpose. Tiles of W rows × 8 output columns are summed in registers, each input column
// loaded once per tile, and transposed on the way out. Each output sums its taps in order t =
// 0, 1, ... starting from w[0]·c (the rounding of the scalar loop).
template <class Real, int T>
void columns_to_rows_scalar(const Real* const* cols, const Real* w, int n, Real* out, int j0, int j1, int i0, int i1) {
  for (int iy = i0; iy < i1; ++iy)
    for (int j = j0; j < j1; ++j) {
      Real s = w[0] * cols[j][iy];
      for (int t = 1; t < T; ++t) s = std::fma(w[t], cols[j + t][iy], s);
      out[size_t(iy) * n + j] = s;
    }
}

#if defined(__AVX__) && defined(__FMA__)
inline void transpose8_store(__m256 r0, __m256 r1, __m256 r2, __m256 r3, __m256 r4, __m256 r5, __m256 r6, __m256 r7,
                             float* out, size_t stride) {
  // r_j holds column j for 8 consecutive rows; store row l = (r_0[l], ..., r_7[l]).
  const __m256 t0 = _mm256_unpacklo_ps(r0, r1), t1 = _mm256_unpackhi_ps(r0, r1);
  const __m256 t2 = _mm256_unpacklo_ps(r2, r3), t3 = _mm256_unpackhi_ps(r2, r3);
  const __m256 t4 = _mm256_unpacklo_ps(r4, r5), t5 = _mm256_unpackhi_ps(r4, r5);
  const __m256 t6 = _mm256_unpacklo_ps(r6, r7), t7 = _mm256_unpackhi_ps(r6, r7);
  const __m256 u0 = _mm256_shuffle_ps(t0, t2, 0x44), u1 = _mm256_shuffle_ps(t0, t2, 0xEE);
  const __m256 u2 = _mm256_shuffle_ps(t1, t3, 0x44), u3 = _mm256_shuffle_ps(t1, t3, 0xEE);
  const __m256 u4 = _mm256_shuffle_ps(t4, t6, 0x44), u5 = _mm256_shuffle_ps(t4, t6, 0xEE);
  const __m256 u6 = _mm256_shuffle_ps(t5, t7, 0x44), u7 = _mm256_shuffle_ps(t5, t7, 0xEE);
  _mm256_storeu_ps(out + 0 * stride, _mm256_permute2f128_ps(u0, u4, 0x20));
  _mm256_storeu_ps(out + 1 * stride, _mm256_permute2f128_ps(u1, u5, 0x20));
  _mm256_storeu_ps(out + 2 * stride, _mm256_permute2f128_ps(u2, u6, 0x20));
  _mm256_storeu_ps(out + 3 * stride, _mm256_permute2f128_ps(u3, u7, 0x20));
  _mm256_storeu_ps(out + 4 * stride, _mm256_permute2f128_ps(u0, u4, 0x31));
  _mm256_storeu_ps(out + 5 * stride, _mm256_permute2f128_ps(u1, u5, 0x31));
  _mm256_storeu_ps(out + 6 * stride, _mm256_permute2f128_ps(u2, u6, 0x31));
  _mm256_storeu_ps(out + 7 * stride, _mm256_permute2f128_ps(u3, u7, 0x31));
}
inline void transpose4_store(__m256d r0, __m256d r1, __m256d r2, __m256d r3, double* out, size_t stride) {
  const __m256d t0 = _mm256_unpacklo_pd(r0, r1), t1 = _mm256_unpackhi_pd(r0, r1);
  const __m256d t2 = _mm256_unpacklo_pd(r2, r3), t3 = _mm256_unpackhi_pd(r2, r3);
  _mm256_storeu_pd(out + 0 * stride, _mm256_permute2f128_pd(t0, t2, 0x20));
  _mm256_storeu_pd(out + 1 * stride, _mm256_permute2f128_pd(t1, t3, 0x20));
  _mm256_storeu_pd(out + 2 * stride, _mm256_permute2f128_pd(t0, t2, 0x31));
  _mm256_storeu_pd(out + 3 * stride, _mm256_permute2f128_pd(t1, t3, 0x31));
}
inline void store_tile(const __m256 (&r)[8], float* out, size_t stride) {
  transpose8_store(r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], out, stride);
}
inline void store_tile(const __m256d (&r)[8], double* out, size_t stride) {
  transpose4_store(r[0], r[1], r[2], r[3], out, stride);
  transpose4_store(r[4], r[5], r[6], r[7], out + 4, stride);
}
#endif

template <class Real, int T>
void columns_to_rows(const Real* const* cols, const Real* w, int n, Real* out) {
#if defined(__AVX__) && defined(__FMA__)
  using S = Simd<Real>;
  constexpr int W = S::kWidth;  // rows per tile
  const int rb = n / W * W, cb = n / 8 * 8;
  const size_t stride = size_t(n);
  typename S::V wv[T];
  for (int t = 0; t < T; ++t) wv[t] = S::set1(w[t]);
  for (int i0 = 0; i0 < rb; i0 += W)
    for (int j0 = 0; j0 < cb; j0 += 8) {
      typename S::V r[8] = {};  // every r[j] is set at q = j first
#pragma GCC unroll 16
      for (int q = 0; q < 8 + T - 1; ++q) {  // input column j0 + q feeds outputs j = q - t
        const typename S::V v = S::loadu(cols[j0 + q] + i0);
#pragma GCC unroll 8
        for (int j = 0; j < 8; ++j) {
          const int t = q - j;
          if (t == 0)
            r[j] = T == 1 ? v : S::mul(wv[0], v);
          else if (t > 0 && t < T)
            r[j] = S::fma(wv[t], v, r[j]);
        }
      }
      store_tile(r, out + size_t(i0) * stride + j0, stride);
    }
  if (cb < n) columns_to_rows_scalar<Real, T>(cols, w, n, out, cb, n, 0, n);
  if (rb < n) columns_to_rows_scalar<Real, T>(cols, w, n, out, 0, cb, rb, n);
#else
  columns_to_rows_scalar<Real, T>(cols, w, n, out, 0, n, 0, n);
#endif
}

// scipy.ndimage's order-5 interpolation weights for the 6 knots floor(x)-2 .. floor(x)+3
// (ni_splines.c, get_spline_interpolation_weights), x = fractional part in [0, 1).
inline void spline5_weights(double x, double* w) {
  double y = x, z = 1.0 - x, t;
  t = y * y;
  w[2] = t * (t * (0.25 - y / 12.0) - 0.5) + 0.55;
  t = z * z;
  w[3] = t * (t * (0.25 - z / 12.0) - 0.5) + 0.55;
  y += 1.0;
  w[1] = y * (y * (y * (y * (y / 24.0 - 0.375) + 1.25) - 1.75) + 0.625) + 0.425;
  z += 1.0;
  w[4] = z * (z * (z * (z * (z / 24.0 - 0.375) + 1.25) - 1.75) + 0.625) + 0.425;
  y = 1.0 - x;
  t = y * y;
  w[0] = y * t * t / 120.0;
  w[5] = 1.0 - w[0] - w[1] - w[2] - w[3] - w[4];
}

// Keys cubic convolution (a = -0.5) for taps floor-1 .. floor+2, x in [0, 1).
inline void cubic_weights(double x, double* w) {
  const double x2 = x * x, x3 = x2 * x;
  w[0] = -0.5 * x3 + x2 - 0.5 * x;
  w[1] = 1.5 * x3 - 2.5 * x2 + 1.0;
  w[2] = -1.5 * x3 + 2.0 * x2 + 0.5 * x;
  w[3] = 0.5 * x3 - 0.5 * x2;
}

// Poles of the quintic B-spline prefilter (ni_splines.c).
constexpr double kSplinePoles[2] = {-0.430575347099973791851434783493520110, -0.043096288203264653822712376822550182};
constexpr int kSplinePad = 12;  // scipy pads 12 px by edge replication for mode 'nearest' (= InfiniteScreen::kPad)

// The quintic B-spline prefilter (scipy's ni_splines.c) on a window of w consecutive columns of a
// padded row of m columns, each column `rows` values (the loops run over rows, so they vectorise):
//   u1 = causal(z1, in), v1 = anticausal(z1, u1), u2 = causal(z2, v1), c = anticausal(z2, u2),
// all four kept (column pointer tables of w entries) so that a later window can continue from
// them. Each causal pass starts with scipy's mirror initialisation when the window begins the
// row (left_u == null; in then has at least min(m, 56) entries: the initialisation reads up to
// |z|^i > 1e-20), or continues from the stored state before the window: u[0] = in[0] + z·left_u.
// Each anti-causal pass starts with scipy's mirror initialisation when the window ends the row
// (right_v == null), or continues from the stored state after it: v[w-1] = z·(right_v - u[w-1]).
// full: the window is the whole row (the z^(m-1) terms of the initialisation are kept; they are
// below 1e-40 for every row the windows are used on).
template <class Real>
struct FilterWindow {
  int w, m, rows;
  bool full;
  const Real* const* in;
  Real* const* u1;
  Real* const* v1;
  Real* const* u2;
  Real* const* c;
  const Real* left_u1 = nullptr;
  const Real* left_u2 = nullptr;
  const Real* right_v1 = nullptr;
  const Real* right_c = nullptr;
};

// Constants of one pole for a row of m columns.
struct PoleConstants {
  double z, zn1;   // z, z^(m-1)
  double norm;     // 1 / (1 - z^(2(m-1)))
  double k;        // z / (z² - 1): the anti-causal mirror initialisation
  int init_terms;  // i = 1 .. init_terms in the causal initialisation
  double zpow[64];
  PoleConstants(double zd, int m) : z(zd), zn1(std::pow(zd, m - 1)), norm(1.0 / (1.0 - zn1 * zn1)), k(zd / (zd * zd - 1.0)) {
    init_terms = 0;
    double zi = zd;
    while (init_terms + 1 < m - 1 && std::abs(zi) > 1e-20 && init_terms < 63) {
      zpow[++init_terms] = zi;
      zi *= zd;
    }
  }
};

// Row r of the window (the scalar form of filter_rows, for rows that do not fill a vector).
template <class Real>
void filter_row_scalar(const FilterWindow<Real>& f, const PoleConstants (&pc)[2], int r) {
  const int w = f.w, m = f.m;
  for (int pole = 0; pole < 2; ++pole) {
    const PoleConstants& P = pc[pole];
    const Real* const* src = pole == 0 ? f.in : f.v1;
    Real* const* cau = pole == 0 ? f.u1 : f.u2;
    Real* const* anti = pole == 0 ? f.v1 : f.c;
    const Real* left = pole == 0 ? f.left_u1 : f.left_u2;
    const Real* right = pole == 0 ? f.right_v1 : f.right_c;
    const Real z = Real(P.z);
    Real x = src[0][r];
    if (left) {
      x = std::fma(z, left[r], x);
    } else {
      const Real zn1 = Real(P.zn1);
      if (f.full) x = std::fma(zn1, src[m - 1][r], x);
      for (int i = 1; i <= P.init_terms; ++i) {
        Real t = src[i][r];
        if (f.full) t = std::fma(zn1, src[m - 1 - i][r], t);
        x = std::fma(Real(P.zpow[i]), t, x);
      }
      if (f.full) x *= Real(P.norm);
    }
    cau[0][r] = x;
    for (int i = 1; i < w; ++i) cau[i][r] = x = std::fma(z, x, src[i][r]);
    x = right ? z * (right[r] - x) : std::fma(z, cau[w - 2][r], x) * Real(P.k);
    anti[w - 1][r] = x;
    for (int i = w - 2; i >= 0; --i) anti[i][r] = x = z * (x - cau[i][r]);
  }
}

#if defined(__AVX__) && defined(__FMA__)
// Rows [r0, r0 + NV·W) of the window, NV vectors of W values, the running values in registers
// (NV = 8: enough independent chains to hide the FMA latency of the recursions).
template <class Real, int NV>
void filter_rows(const FilterWindow<Real>& f, const PoleConstants (&pc)[2], int r0) {
  using S = Simd<Real>;
  using V = typename S::V;
  constexpr int W = S::kWidth;
  const int w = f.w, m = f.m;
  V run[NV], t[NV], u[NV];
  auto load = [&](const Real* col, V* dst) {
    for (int v = 0; v < NV; ++v) dst[v] = S::loadu(col + r0 + v * W);
  };
  auto store = [&](Real* col) {
    for (int v = 0; v < NV; ++v) S::storeu(col + r0 + v * W, run[v]);
  };
  for (int pole = 0; pole < 2; ++pole) {
    const PoleConstants& P = pc[pole];
    const Real* const* src = pole == 0 ? f.in : f.v1;
    Real* const* cau = pole == 0 ? f.u1 : f.u2;
    Real* const* anti = pole == 0 ? f.v1 : f.c;
    const Real* left = pole == 0 ? f.left_u1 : f.left_u2;
    const Real* right = pole == 0 ? f.right_v1 : f.right_c;
    const V z = S::set1(Real(P.z));
    load(src[0], run);
    if (left) {
      load(left, t);
      for (int v = 0; v < NV; ++v) run[v] = S::fma(z, t[v], run[v]);
    } else {
      const V zn1 = S::set1(Real(P.zn1));
      if (f.full) {
        load(src[m - 1], t);
        for (int v = 0; v < NV; ++v) run[v] = S::fma(zn1, t[v], run[v]);
      }
      for (int i = 1; i <= P.init_terms; ++i) {
        const V zi = S::set1(Real(P.zpow[i]));
        load(src[i], t);
        if (f.full) {
          load(src[m - 1 - i], u);
          for (int v = 0; v < NV; ++v) t[v] = S::fma(zn1, u[v], t[v]);
        }
        for (int v = 0; v < NV; ++v) run[v] = S::fma(zi, t[v], run[v]);
      }
      if (f.full) {
        const V norm = S::set1(Real(P.norm));
        for (int v = 0; v < NV; ++v) run[v] = S::mul(run[v], norm);
      }
    }
    store(cau[0]);
    for (int i = 1; i < w; ++i) {
      load(src[i], t);
      for (int v = 0; v < NV; ++v) run[v] = S::fma(z, run[v], t[v]);
      store(cau[i]);
    }
    if (right) {
      load(right, t);
      for (int v = 0; v < NV; ++v) run[v] = S::mul(z, S::sub(t[v], run[v]));
    } else {  // c[w-1] = (z c[w-2] + c[w-1]) k
      const V k = S::set1(Real(P.k));
      load(cau[w - 2], t);
      for (int v = 0; v < NV; ++v) run[v] = S::mul(S::fma(z, t[v], run[v]), k);
    }
    store(anti[w - 1]);
    for (int i = w - 2; i >= 0; --i) {
      load(cau[i], t);
      for (int v = 0; v < NV; ++v) run[v] = S::mul(z, S::sub(run[v], t[v]));
      store(anti[i]);
    }
  }
}
#endif

template <class Real>
void spline5_filter(const FilterWindow<Real>& f) {
  const PoleConstants pc[2] = {PoleConstants(kSplinePoles[0], f.m), PoleConstants(kSplinePoles[1], f.m)};
#if defined(__AVX__) && defined(__FMA__)
  constexpr int W = Simd<Real>::kWidth;
#else
  constexpr int W = 1;
#endif
  int r0 = 0;
#if defined(__AVX__) && defined(__FMA__)
  for (; r0 + 8 * W <= f.rows; r0 += 8 * W) filter_rows<Real, 8>(f, pc, r0);
  for (; r0 + 4 * W <= f.rows; r0 += 4 * W) filter_rows<Real, 4>(f, pc, r0);
  for (; r0 + W <= f.rows; r0 += W) filter_rows<Real, 1>(f, pc, r0);
#endif
  for (; r0 < f.rows; ++r0) filter_row_scalar(f, pc, r0);  // rows that do not fill a vector
}

}  // namespace sapps::screen_kernels
