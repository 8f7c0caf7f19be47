#pragma once
// The fused per-row kernel of PupilReadout (see pupil_readout.hpp), written once and compiled
// twice: pupil_readout_avx2.cpp (8 float lanes, the portable baseline) and pupil_readout_avx512.cpp
// (16 lanes), chosen at run time by readout_isa(). Each includer defines SAPPS_READOUT_NS and
// SAPPS_READOUT_LANES, so the two copies never share a symbol.
#include <algorithm>
#include <cmath>
#include <immintrin.h>
#include "core/sincos.hpp"
#include "optics/pupil_readout_view.hpp"

namespace sapps::SAPPS_READOUT_NS {

inline int round_up16(int v) { return (v + 15) / 16 * 16; }

// Lane-wise partial sums: 8 independent accumulators per quantity, so that the loops vectorise
// without reassociation and the horizontal sums happen once per evaluation, not once per row.
constexpr int kLanes = SAPPS_READOUT_LANES;

// out[j] = Σ_l v[j][l] for eight lane arrays. Each is folded to one 256-bit register, then the eight
// are summed by a transpose tree of pairwise adds: ~20 instructions, where eight separate horizontal
// sums compile to eight chains of dependent scalar adds.
inline void sum_lanes8(const float (*v)[kLanes], float* out) {
  __m256 y[8];
  for (int j = 0; j < 8; ++j) {
    __m256 s = _mm256_loadu_ps(v[j]);
    for (int o = 8; o < kLanes; o += 8) s = _mm256_add_ps(s, _mm256_loadu_ps(v[j] + o));
    y[j] = s;
  }
  const __m256 h01 = _mm256_hadd_ps(y[0], y[1]), h23 = _mm256_hadd_ps(y[2], y[3]);
  const __m256 h45 = _mm256_hadd_ps(y[4], y[5]), h67 = _mm256_hadd_ps(y[6], y[7]);
  const __m256 q0 = _mm256_hadd_ps(h01, h23), q1 = _mm256_hadd_ps(h45, h67);  // 128-bit halves: j = 0..3 | 4..7
  const __m256 lo = _mm256_permute2f128_ps(q0, q1, 0x20), hi = _mm256_permute2f128_ps(q0, q1, 0x31);
  _mm256_storeu_ps(out, _mm256_add_ps(lo, hi));
}

inline void sum_lanes8(const double (*v)[kLanes], double* out) {
  __m256d y[8];
  for (int j = 0; j < 8; ++j) {
    __m256d s = _mm256_loadu_pd(v[j]);
    for (int o = 4; o < kLanes; o += 4) s = _mm256_add_pd(s, _mm256_loadu_pd(v[j] + o));
    y[j] = s;
  }
  for (int g = 0; g < 2; ++g) {
    const __m256d h01 = _mm256_hadd_pd(y[4 * g], y[4 * g + 1]), h23 = _mm256_hadd_pd(y[4 * g + 2], y[4 * g + 3]);
    const __m256d lo = _mm256_permute2f128_pd(h01, h23, 0x20), hi = _mm256_permute2f128_pd(h01, h23, 0x31);
    _mm256_storeu_pd(out + 4 * g, _mm256_add_pd(lo, hi));
  }
}

template <typename Real>
struct RowInputs {
  const Real* x;                                   // x/R per column
  const Real *even_p, *odd_p, *even_m, *odd_m;     // general polynomial parts (turns)
  const Real *sp, *sm, *ep, *em;                   // screen / extra rows at +y, −y (from the centre)
  const Real* mask;
  Real inv2pi;
  Real cp[4], cm[4];                               // cubic polynomial coefficients of the row at ±y
  Real* out[8];                                    // folded fields: ee re, im, oe, eo, oo
};

// One row: phase at the four mirror pixels, exp(iφ) and the Hadamard folding into parity classes.
// kPoly: 0 cubic (fused), 1 precomputed parts, 2 none. Compile-time flags keep the loop branch-free.
template <typename Real, int kPoly, bool kScreen, bool kExtra>
[[gnu::noinline]] void row_pass(const RowInputs<Real>& in, int begin, int end) noexcept {
  Real* __restrict f0r = in.out[0];
  Real* __restrict f0i = in.out[1];
  Real* __restrict f1r = in.out[2];
  Real* __restrict f1i = in.out[3];
  Real* __restrict f2r = in.out[4];
  Real* __restrict f2i = in.out[5];
  Real* __restrict f3r = in.out[6];
  Real* __restrict f3i = in.out[7];
  const Real p0 = in.cp[0], p1 = in.cp[1], p2 = in.cp[2], p3 = in.cp[3];
  const Real m0 = in.cm[0], m1 = in.cm[1], m2 = in.cm[2], m3 = in.cm[3];
  const Real k = in.inv2pi;
#pragma omp simd
  for (int col = begin; col < end; ++col) {
    Real t0, t1, t2, t3;
    if constexpr (kPoly == 0) {
      const Real x = in.x[col], x2 = x * x;
      const Real ep = p0 + p2 * x2, op = x * (p1 + p3 * x2);
      const Real em = m0 + m2 * x2, om = x * (m1 + m3 * x2);
      t0 = ep + op, t1 = ep - op, t2 = em + om, t3 = em - om;
    } else if constexpr (kPoly == 1) {
      t0 = in.even_p[col] + in.odd_p[col], t1 = in.even_p[col] - in.odd_p[col];
      t2 = in.even_m[col] + in.odd_m[col], t3 = in.even_m[col] - in.odd_m[col];
    } else {
      t0 = t1 = t2 = t3 = Real(0);
    }
    if constexpr (kScreen) {
      t0 += in.sp[col] * k;
      t1 += in.sp[-1 - col] * k;
      t2 += in.sm[col] * k;
      t3 += in.sm[-1 - col] * k;
    }
    if constexpr (kExtra) {
      t0 += in.ep[col] * k;
      t1 += in.ep[-1 - col] * k;
      t2 += in.em[col] * k;
      t3 += in.em[-1 - col] * k;
    }
    Real s0, c0, s1, c1, s2, c2, s3, c3;
    sincos_turns(t0, s0, c0);
    sincos_turns(t1, s1, c1);
    sincos_turns(t2, s2, c2);
    sincos_turns(t3, s3, c3);
    const Real m = in.mask[col];
    const Real cpp = c0 + c1, cmm = c0 - c1, dpp = c2 + c3, dmm = c2 - c3;
    const Real spp = s0 + s1, smm = s0 - s1, tpp = s2 + s3, tmm = s2 - s3;
    f0r[col] = m * (cpp + dpp);
    f0i[col] = m * (spp + tpp);
    f1r[col] = m * (cmm + dmm);
    f1i[col] = m * (smm + tmm);
    f2r[col] = m * (cpp - dpp);
    f2i[col] = m * (spp - tpp);
    f3r[col] = m * (cmm - dmm);
    f3i[col] = m * (smm - tmm);
  }
}

// Row pass of the separable samples for U values of |x| at once: out[j*stride + k] = Σ_col
// (cos|sin)(u_j x_col) · field_k[col], k = class*2 + (re, im) (cos for the even-in-x classes ee, eo).
// The first lane block assigns (lp >= kLanes): zero-initialising the array compiles to a `rep stos`,
// which cost more than the sums.
template <typename Real, int U>
inline void separable_row(const Real* const (&tc)[U], const Real* const (&ts)[U], const Real* const (&f)[8], int lp,
                          Real* out, size_t stride) {
  alignas(64) Real a[U][8][kLanes];
  for (int j = 0; j < U; ++j) {
#pragma omp simd
    for (int l = 0; l < kLanes; ++l)
      for (int k = 0; k < 8; ++k) a[j][k][l] = ((k & 2) ? ts[j][l] : tc[j][l]) * f[k][l];
  }
  for (int c0 = kLanes; c0 < lp; c0 += kLanes)
    for (int j = 0; j < U; ++j) {
#pragma omp simd
      for (int l = 0; l < kLanes; ++l) {
        const int col = c0 + l;
        const Real c = tc[j][col], sn = ts[j][col];
        a[j][0][l] += c * f[0][col];
        a[j][1][l] += c * f[1][col];
        a[j][2][l] += sn * f[2][col];
        a[j][3][l] += sn * f[3][col];
        a[j][4][l] += c * f[4][col];
        a[j][5][l] += c * f[5][col];
        a[j][6][l] += sn * f[6][col];
        a[j][7][l] += sn * f[7][col];
      }
    }
  for (int j = 0; j < U; ++j) sum_lanes8(a[j], out + j * stride);
}

// V consecutive v of the column pass for one u; t = row sums [row][k] of that u.
template <typename Real, int V>
void column_block(const ReadoutKernelView<Real>& kv, const Real* __restrict t, int u, int v0, double* sep_d) {
  const int h = kv.half;
  const Real* __restrict y8 = kv.ty8 + size_t(v0) * h * 8;
  Real b[V][8] = {};
  for (int r = 0; r < h; ++r)
    for (int j = 0; j < V; ++j) {
#pragma omp simd
      for (int k = 0; k < 8; ++k) b[j][k] += y8[(size_t(j) * h + r) * 8 + k] * t[r * 8 + k];
    }
  for (int j = 0; j < V; ++j)
    for (int c = 0; c < 4; ++c) {
      double* sv = sep_d + 2 * ((c * kv.nux + u) * kv.nvy + v0 + j);
      sv[0] = b[j][2 * c];
      sv[1] = b[j][2 * c + 1];
    }
}

template <typename Real>
void readout_kernel(const ReadoutKernelView<Real>& kv, const Real* screen, const Real* extra, const double* poly,
                    const ReadoutScratch<Real>& buf) {
  const int h = kv.half, n = kv.n;
  const int hp = round_up16(h);
  const Real inv2pi = Real(kv.screen_scale / (2 * M_PI));
  // Row scratch: the 4 folded fields (re, im) and, for general polynomials, the mirror's even and
  // odd parts in x at +y and −y.
  Real* scratch = buf.fields;  // 12 * hp
  Real* fre[4];
  Real* fim[4];
  for (int c = 0; c < 4; ++c) {
    fre[c] = scratch + (2 * c) * hp;
    fim[c] = scratch + (2 * c + 1) * hp;
  }
  Real* even_p = scratch + 8 * hp;
  Real* odd_p = scratch + 9 * hp;
  Real* even_m = scratch + 10 * hp;
  Real* odd_m = scratch + 11 * hp;

  const int nd = kv.num_dense;
  double* acc = buf.dense_sums;  // 2 * nd, zeroed by the caller
  double* sep_d = buf.sample_sums;  // [cls][u][v][re/im]
  Real* row_sums = buf.row_sums;  // [u][row][class re/im]
  const int np = kv.degree + 1;
  const bool cubic = poly && kv.degree <= 3;  // fused fast path: e = c0 + c2 x², o = x (c1 + c3 x²)
  const Real* xcol = kv.xpow + (kv.degree >= 1 ? hp : 0);  // x/R per column (degree >= 1)
  const Real* scr = screen;
  const Real* ext = extra;

  for (int r = 0; r < h; ++r) {
    const int len = kv.row_len[r];
    if (len == 0) {
      for (int u = 0; u < kv.nux; ++u)
        for (int k = 0; k < 8; ++k) row_sums[(size_t(u) * h + r) * 8 + k] = Real(0);
      continue;
    }
    const int lp = round_up16(len);  // padded columns carry mask 0
    const int iy_p = h + r, iy_m = h - 1 - r;
    const Real* mask = kv.mask + kv.row_offset[r];

    // Mirror polynomial coefficients of this row, in turns: c_a(±y) = Σ_b poly[a][b] (±y)^b.
    Real cp[16] = {}, cm[16] = {};
    if (poly) {
      for (int ia = 0; ia < np; ++ia) {
        double vp = 0, vm = 0;
        for (int ib = 0; ib < np; ++ib) {
          const double term = poly[ia * np + ib] * kv.ypow[ib * h + r];
          vp += term;
          vm += (ib & 1) ? -term : term;
        }
        cp[ia] = Real(vp);
        cm[ia] = Real(vm);
      }
    }
    if (poly && !cubic) {
      for (int col = 0; col < lp; ++col) even_p[col] = odd_p[col] = even_m[col] = odd_m[col] = Real(0);
      for (int ia = 0; ia < np; ++ia) {
        const Real* xp = kv.xpow + ia * hp;
        Real* ep = (ia & 1) ? odd_p : even_p;
        Real* em = (ia & 1) ? odd_m : even_m;
        const Real a_p = cp[ia], a_m = cm[ia];
#pragma omp simd
        for (int col = 0; col < lp; ++col) {
          ep[col] += a_p * xp[col];
          em[col] += a_m * xp[col];
        }
      }
    }
    const Real p0 = cp[0], p1 = cp[1], p2 = cp[2], p3 = cp[3];
    const Real m0 = cm[0], m1 = cm[1], m2 = cm[2], m3 = cm[3];
    // Map rows at +y and −y; the −x pixels run backwards from the centre.
    const Real* sp = scr ? scr + iy_p * n + h : nullptr;
    const Real* sm = scr ? scr + iy_m * n + h : nullptr;
    const Real* xp_ = ext ? ext + iy_p * n + h : nullptr;
    const Real* xm_ = ext ? ext + iy_m * n + h : nullptr;
    Real* f0r = fre[0];
    Real* f0i = fim[0];
    Real* f1r = fre[1];
    Real* f1i = fim[1];
    Real* f2r = fre[2];
    Real* f2i = fim[2];
    Real* f3r = fre[3];
    Real* f3i = fim[3];
    // Phase in turns at (+x,+y), (−x,+y), (+x,−y), (−x,−y), exp(iφ), and the parity folding: one pass.
    RowInputs<Real> in{xcol, even_p, odd_p, even_m, odd_m, sp, sm, xp_, xm_, mask, inv2pi,
                       {p0, p1, p2, p3}, {m0, m1, m2, m3}, {f0r, f0i, f1r, f1i, f2r, f2i, f3r, f3i}};
    const int mode = (cubic ? 0 : poly ? 1 : 2) * 4 + (sp ? 2 : 0) + (xp_ ? 1 : 0);
    // One pass over the padded row [0, lp): the maps are full rows, so reading past len stays inside
    // them as long as col < h, and the padding's mask 0 zeroes its fields. Whole lanes, no scalar
    // remainder loop, except where the padding would run past the quadrant's edge.
    const int mapped = lp < h ? lp : h;
    switch (mode) {
      case 0: row_pass<Real, 0, false, false>(in, 0, mapped); break;
      case 1: row_pass<Real, 0, false, true>(in, 0, mapped); break;
      case 2: row_pass<Real, 0, true, false>(in, 0, mapped); break;
      case 3: row_pass<Real, 0, true, true>(in, 0, mapped); break;
      case 4: row_pass<Real, 1, false, false>(in, 0, mapped); break;
      case 5: row_pass<Real, 1, false, true>(in, 0, mapped); break;
      case 6: row_pass<Real, 1, true, false>(in, 0, mapped); break;
      case 7: row_pass<Real, 1, true, true>(in, 0, mapped); break;
      case 8: row_pass<Real, 2, false, false>(in, 0, mapped); break;
      case 9: row_pass<Real, 2, false, true>(in, 0, mapped); break;
      case 10: row_pass<Real, 2, true, false>(in, 0, mapped); break;
      default: row_pass<Real, 2, true, true>(in, 0, mapped); break;
    }
    if (mapped < lp) row_pass<Real, 2, false, false>(in, mapped, lp);
    // Dense kernels (fibre modes), four at a time so that their sums stay in registers.
    for (int k0 = 0; k0 < nd; k0 += 4) {
      const int kn = nd - k0 < 4 ? nd - k0 : 4;
      const Real* w[4];
      const Real* er[4];
      const Real* ei[4];
      for (int j = 0; j < 4; ++j) {
        const DenseKernelView<Real>& kern = kv.dense[k0 + (j < kn ? j : kn - 1)];
        w[j] = kern.weights + kv.row_offset[r];
        er[j] = fre[kern.cls];
        ei[j] = fim[kern.cls];
      }
      alignas(64) Real sums[8][kLanes];  // re of kernels 0..3, then im; first block assigns (as below)
      for (int j = 0; j < 4; ++j) {
#pragma omp simd
        for (int l = 0; l < kLanes; ++l) {
          sums[j][l] = w[j][l] * er[j][l];
          sums[4 + j][l] = w[j][l] * ei[j][l];
        }
      }
      for (int c0 = kLanes; c0 < lp; c0 += kLanes) {
        for (int j = 0; j < 4; ++j) {
#pragma omp simd
          for (int l = 0; l < kLanes; ++l) {
            sums[j][l] += w[j][c0 + l] * er[j][c0 + l];
            sums[4 + j][l] += w[j][c0 + l] * ei[j][c0 + l];
          }
        }
      }
      Real total[8];
      sum_lanes8(sums, total);
      for (int j = 0; j < kn; ++j) {
        acc[2 * (k0 + j)] += total[j];
        acc[2 * (k0 + j) + 1] += total[4 + j];
      }
    }
    // Separable samples, row pass: for each distinct |x|, the x-transformed folded fields of this row.
    for (int u = 0; u < kv.nux; ++u) {
      const Real* __restrict tc = kv.tx_cos + u * hp;
      const Real* __restrict ts = kv.tx_sin + u * hp;
      if (u == kv.u_zero) {  // x = 0: cos = 1 (the table holds it), sin = 0, half the sums
        alignas(64) Real a[8][kLanes];
#pragma omp simd
        for (int l = 0; l < kLanes; ++l) {
          a[0][l] = tc[l] * f0r[l];
          a[1][l] = tc[l] * f0i[l];
          a[2][l] = a[3][l] = a[6][l] = a[7][l] = Real(0);
          a[4][l] = tc[l] * f2r[l];
          a[5][l] = tc[l] * f2i[l];
        }
        for (int c0 = kLanes; c0 < lp; c0 += kLanes) {
#pragma omp simd
          for (int l = 0; l < kLanes; ++l) {
            const int col = c0 + l;
            a[0][l] += tc[col] * f0r[col];
            a[1][l] += tc[col] * f0i[col];
            a[4][l] += tc[col] * f2r[col];
            a[5][l] += tc[col] * f2i[col];
          }
        }
        sum_lanes8(a, row_sums + (size_t(u) * h + r) * 8);
        continue;
      }
      // Two u per pass where their 16 accumulators fit in registers (AVX-512 float): each field
      // block is then loaded once for 16 FMAs instead of 8, and the pass is no longer load-bound.
      const Real* fields8[8] = {f0r, f0i, f1r, f1i, f2r, f2i, f3r, f3i};
      constexpr bool kPairs = kLanes == 16 && sizeof(Real) == 4;
      if (kPairs && u + 1 < kv.nux && u + 1 != kv.u_zero) {
        const Real* tcs[2] = {tc, kv.tx_cos + (u + 1) * hp};
        const Real* tss[2] = {ts, kv.tx_sin + (u + 1) * hp};
        separable_row<Real, 2>(tcs, tss, fields8, lp, row_sums + (size_t(u) * h + r) * 8, size_t(h) * 8);
        ++u;
      } else {
        const Real* tcs[1] = {tc};
        const Real* tss[1] = {ts};
        separable_row<Real, 1>(tcs, tss, fields8, lp, row_sums + (size_t(u) * h + r) * 8, size_t(h) * 8);
      }
    }
  }

  // Separable samples, column pass: S_k[u][v] = Σ_rows T_k[u][row] · (cos|sin)(v y_row), all 8 k at
  // once, for blocks of v so that independent accumulators hide the FMA latency.
  for (int u = 0; u < kv.nux; ++u) {
    const Real* t = row_sums + size_t(u) * h * 8;
    int v = 0;
    for (; v + 8 <= kv.nvy; v += 8) column_block<Real, 8>(kv, t, u, v, sep_d);
    for (; v + 4 <= kv.nvy; v += 4) column_block<Real, 4>(kv, t, u, v, sep_d);
    for (; v < kv.nvy; ++v) column_block<Real, 1>(kv, t, u, v, sep_d);
  }
}

void readout_kernel_entry(const ReadoutKernelView<float>& v, const float* screen, const float* extra, const double* poly,
                          const ReadoutScratch<float>& s) {
  readout_kernel<float>(v, screen, extra, poly, s);
}
void readout_kernel_entry(const ReadoutKernelView<double>& v, const double* screen, const double* extra, const double* poly,
                          const ReadoutScratch<double>& s) {
  readout_kernel<double>(v, screen, extra, poly, s);
}

}  // namespace sapps::SAPPS_READOUT_NS
