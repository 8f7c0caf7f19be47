#include "optics/pupil_readout.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "core/sincos.hpp"

namespace sapps {
namespace {

using cd = std::complex<double>;

// (−i)^k
cd minus_i_pow(int k) {
  static const cd table[4] = {cd(1, 0), cd(0, -1), cd(-1, 0), cd(0, 1)};
  return table[k & 3];
}

int round_up8(int v) { return (v + 7) / 8 * 8; }

// Distinct absolute values (exact up to 1e-15 relative) and, per sample, its index and sign.
void distinct_abs(const std::vector<double>& values, std::vector<double>& distinct, std::vector<int>& index,
                  std::vector<double>& sign) {
  for (double v : values) {
    const double a = std::fabs(v);
    int found = -1;
    for (size_t k = 0; k < distinct.size(); ++k)
      if (std::fabs(distinct[k] - a) <= 1e-15 * std::max(a, 1e-300)) found = int(k);
    if (found < 0) {
      distinct.push_back(a);
      found = int(distinct.size()) - 1;
    }
    index.push_back(found);
    sign.push_back(v < 0 ? -1.0 : 1.0);
  }
}

}  // namespace

template <typename Real>
PupilReadout<Real>::PupilReadout(const ReadoutSpec& spec) {
  const Grid& pg = spec.pupil;
  if (pg.n % 2 != 0 || !pg.is_symmetric())
    throw InputError("pupil readout: the pupil grid must be symmetric with an even number of pixels (got " +
                     std::to_string(pg.n) + ")");
  if (int(spec.aperture.size()) != pg.size()) throw InputError("pupil readout: aperture size does not match the grid");
  n_ = pg.n;
  half_ = n_ / 2;
  screen_scale_ = spec.screen_scale;
  const auto& ap = spec.aperture;
  for (int iy = 0; iy < n_; ++iy)
    for (int ix = 0; ix < n_; ++ix) {
      const double v = ap[iy * n_ + ix];
      if (v != ap[iy * n_ + (n_ - 1 - ix)] || v != ap[(n_ - 1 - iy) * n_ + ix])
        throw InputError("pupil readout: the aperture must be mirror-symmetric in x and y");
      aperture_pixels_ += v != 0;
    }

  // Quadrant rows: row r is iy = half + r; its pixels are ix = half + col, col < row_len.
  row_len_.assign(half_, 0);
  row_offset_.assign(half_, 0);
  for (int r = 0; r < half_; ++r) {
    for (int col = 0; col < half_; ++col)
      if (ap[(half_ + r) * n_ + half_ + col] != 0) row_len_[r] = col + 1;
    row_offset_[r] = padded_;
    padded_ += round_up8(row_len_[r]);
  }
  mask_.assign(padded_, Real(0));
  for (int r = 0; r < half_; ++r)
    for (int col = 0; col < row_len_[r]; ++col) mask_[row_offset_[r] + col] = Real(ap[(half_ + r) * n_ + half_ + col]);

  const double a = 2 * M_PI / (spec.wavelength * spec.focal_length);
  const cd pupil_factor = spec.amplitude * pg.pixel_area() / cd(0, spec.wavelength * spec.focal_length);
  std::vector<double> xq(half_);
  for (int k = 0; k < half_; ++k) xq[k] = pg.coord(half_ + k);

  // Dense kernels from focal-plane functions, one per nonzero parity class.
  num_overlaps_ = int(spec.focal_functions.size());
  if (num_overlaps_ > 0) {
    const Grid& fg = spec.focal;
    if (fg.n % 2 != 0 || !fg.is_symmetric())
      throw InputError("pupil readout: the focal grid must be symmetric with an even number of pixels");
    const int hf = fg.n / 2;
    Eigen::MatrixXd tcos_x(half_, hf), tsin_x(half_, hf);
    for (int q = 0; q < half_; ++q)
      for (int f = 0; f < hf; ++f) {
        const double arg = a * xq[q] * fg.coord(hf + f);
        tcos_x(q, f) = std::cos(arg);
        tsin_x(q, f) = std::sin(arg);
      }
    for (int j = 0; j < num_overlaps_; ++j) {
      const auto& m = spec.focal_functions[j];
      if (int(m.size()) != fg.size()) throw InputError("pupil readout: focal function size does not match the focal grid");
      double total = 0;
      for (double v : m) total += v * v;
      for (int cls = 0; cls < 4; ++cls) {
        const int sx = cls & 1, sy = cls >> 1;
        const double px = sx ? -1 : 1, py = sy ? -1 : 1;
        Eigen::MatrixXd mc(hf, hf);  // (fy, fx)
        double part = 0;
        for (int fy = 0; fy < hf; ++fy)
          for (int fx = 0; fx < hf; ++fx) {
            const double m1 = m[(hf + fy) * fg.n + hf + fx], m2 = m[(hf + fy) * fg.n + hf - 1 - fx];
            const double m3 = m[(hf - 1 - fy) * fg.n + hf + fx], m4 = m[(hf - 1 - fy) * fg.n + hf - 1 - fx];
            mc(fy, fx) = 0.25 * (m1 + px * m2 + py * m3 + px * py * m4);
            part += mc(fy, fx) * mc(fy, fx);
          }
        if (part * 4 <= 1e-24 * total) continue;  // this parity class is absent
        const Eigen::MatrixXd& ty = sy ? tsin_x : tcos_x;  // rows and columns share coordinates
        const Eigen::MatrixXd& tx = sx ? tsin_x : tcos_x;
        const Eigen::MatrixXd r = ty * mc * tx.transpose();  // (row, col)
        DenseKernel k;
        k.cls = cls;
        k.overlap = j;
        k.factor = 4.0 * pupil_factor * fg.pixel_area() * minus_i_pow(sx + sy);
        k.weights.assign(padded_, Real(0));
        for (int row = 0; row < half_; ++row)
          for (int col = 0; col < row_len_[row]; ++col) k.weights[row_offset_[row] + col] = Real(r(row, col));
        dense_.push_back(std::move(k));
      }
    }
  }

  // Separable point samples.
  sample_x_ = spec.sample_x;
  sample_y_ = spec.sample_y;
  std::vector<double> ux, vy;
  distinct_abs(sample_x_, ux, sx_index_, sx_sign_);
  distinct_abs(sample_y_, vy, sy_index_, sy_sign_);
  nux_ = int(ux.size());
  nvy_ = int(vy.size());
  const int hp = round_up8(half_);  // tables are padded with zeros to whole lanes
  tx_cos_.assign(size_t(nux_) * hp, Real(0));
  tx_sin_.assign(size_t(nux_) * hp, Real(0));
  for (int u = 0; u < nux_; ++u)
    for (int col = 0; col < half_; ++col) {
      tx_cos_[u * hp + col] = Real(std::cos(a * xq[col] * ux[u]));
      tx_sin_[u * hp + col] = Real(std::sin(a * xq[col] * ux[u]));
    }
  ty_cos_r_.assign(size_t(nvy_) * half_, Real(0));
  ty_sin_r_.assign(size_t(nvy_) * half_, Real(0));
  for (int v = 0; v < nvy_; ++v)
    for (int row = 0; row < half_; ++row) {
      ty_cos_r_[v * half_ + row] = Real(std::cos(a * xq[row] * vy[v]));
      ty_sin_r_[v * half_ + row] = Real(std::sin(a * xq[row] * vy[v]));
    }
  sample_factor_ = pupil_factor;

  degree_ = spec.polynomial_degree;
  const int np = degree_ + 1;
  if (degree_ > 15) throw InputError("pupil readout: polynomial degree above 15");
  xpow_.assign(size_t(np) * hp, Real(0));
  ypow_.assign(size_t(np) * half_, 0);
  for (int p = 0; p < np; ++p)
    for (int k = 0; k < half_; ++k) {
      xpow_[p * hp + k] = Real(std::pow(xq[k] / spec.polynomial_radius, p));
      ypow_[p * half_ + k] = std::pow(xq[k] / spec.polynomial_radius, p);
    }
}

namespace {
// Lane-wise partial sums: 8 independent accumulators per quantity, so that the loops vectorise
// without reassociation and the horizontal sums happen once per evaluation, not once per row.
constexpr int kLanes = 8;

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
}  // namespace

template <typename Real>
void PupilReadout<Real>::evaluate(const Real* screen, const Real* extra, const double* poly, ReadoutResult& out) const {
  const int h = half_, n = n_;
  const int hp = round_up8(h);
  const Real inv2pi = Real(screen_scale_ / (2 * M_PI));
  // Row scratch: the 4 folded fields (re, im) and, for general polynomials, the mirror's even and
  // odd parts in x at +y and −y.
  thread_local AlignedVector<Real> scratch;
  scratch.resize(size_t(12) * hp);
  Real* fre[4];
  Real* fim[4];
  for (int c = 0; c < 4; ++c) {
    fre[c] = scratch.data() + (2 * c) * hp;
    fim[c] = scratch.data() + (2 * c + 1) * hp;
  }
  Real* even_p = scratch.data() + 8 * hp;
  Real* odd_p = scratch.data() + 9 * hp;
  Real* even_m = scratch.data() + 10 * hp;
  Real* odd_m = scratch.data() + 11 * hp;

  const int nd = int(dense_.size());
  thread_local std::vector<double> acc;
  acc.assign(2 * size_t(nd), 0.0);
  const int ns = 4 * nux_ * nvy_;
  thread_local std::vector<double> sep_d;                   // [cls][u][v][re/im]
  sep_d.assign(2 * size_t(ns), 0.0);
  thread_local AlignedVector<Real> row_sums;                 // [u][class re/im][row]; empty rows stay 0
  row_sums.assign(8 * size_t(nux_) * h, Real(0));
  const int np = degree_ + 1;
  const bool cubic = poly && degree_ <= 3;  // fused fast path: e = c0 + c2 x², o = x (c1 + c3 x²)
  const Real* xcol = xpow_.data() + (degree_ >= 1 ? hp : 0);  // x/R per column (degree >= 1)
  const Real* scr = screen;
  const Real* ext = extra;

  for (int r = 0; r < h; ++r) {
    const int len = row_len_[r];
    if (len == 0) continue;
    const int lp = round_up8(len);  // padded columns carry mask 0
    const int iy_p = h + r, iy_m = h - 1 - r;
    const Real* mask = mask_.data() + row_offset_[r];

    // Mirror polynomial coefficients of this row, in turns: c_a(±y) = Σ_b poly[a][b] (±y)^b.
    Real cp[16] = {}, cm[16] = {};
    if (poly) {
      for (int ia = 0; ia < np; ++ia) {
        double vp = 0, vm = 0;
        for (int ib = 0; ib < np; ++ib) {
          const double term = poly[ia * np + ib] * ypow_[ib * h + r];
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
        const Real* xp = xpow_.data() + ia * hp;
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
    // Columns [0, len) read the maps; the padding [len, lp) carries phase 0 and mask 0.
    switch (mode) {
      case 0: row_pass<Real, 0, false, false>(in, 0, len); break;
      case 1: row_pass<Real, 0, false, true>(in, 0, len); break;
      case 2: row_pass<Real, 0, true, false>(in, 0, len); break;
      case 3: row_pass<Real, 0, true, true>(in, 0, len); break;
      case 4: row_pass<Real, 1, false, false>(in, 0, len); break;
      case 5: row_pass<Real, 1, false, true>(in, 0, len); break;
      case 6: row_pass<Real, 1, true, false>(in, 0, len); break;
      case 7: row_pass<Real, 1, true, true>(in, 0, len); break;
      case 8: row_pass<Real, 2, false, false>(in, 0, len); break;
      case 9: row_pass<Real, 2, false, true>(in, 0, len); break;
      case 10: row_pass<Real, 2, true, false>(in, 0, len); break;
      default: row_pass<Real, 2, true, true>(in, 0, len); break;
    }
    row_pass<Real, 2, false, false>(in, len, lp);
    // Dense kernels (fibre modes), four at a time so that their sums stay in registers.
    for (int k0 = 0; k0 < nd; k0 += 4) {
      const int kn = std::min(4, nd - k0);
      const Real* w[4];
      const Real* er[4];
      const Real* ei[4];
      for (int j = 0; j < 4; ++j) {
        const DenseKernel& kern = dense_[k0 + std::min(j, kn - 1)];
        w[j] = kern.weights.data() + row_offset_[r];
        er[j] = fre[kern.cls];
        ei[j] = fim[kern.cls];
      }
      Real sr[4][kLanes] = {}, si[4][kLanes] = {};
      for (int c0 = 0; c0 < lp; c0 += kLanes) {
        for (int j = 0; j < 4; ++j) {
#pragma omp simd
          for (int l = 0; l < kLanes; ++l) {
            sr[j][l] += w[j][c0 + l] * er[j][c0 + l];
            si[j][l] += w[j][c0 + l] * ei[j][c0 + l];
          }
        }
      }
      for (int j = 0; j < kn; ++j) {
        Real a = 0, b = 0;
        for (int l = 0; l < kLanes; ++l) a += sr[j][l], b += si[j][l];
        acc[2 * (k0 + j)] += a;
        acc[2 * (k0 + j) + 1] += b;
      }
    }
    // Separable samples, row pass: for each distinct |x|, the x-transformed folded fields of this row.
    for (int u = 0; u < nux_; ++u) {
      const Real* __restrict tc = tx_cos_.data() + u * hp;
      const Real* __restrict ts = tx_sin_.data() + u * hp;
      Real a0 = 0, a1 = 0, a2 = 0, a3 = 0, a4 = 0, a5 = 0, a6 = 0, a7 = 0;
#pragma omp simd reduction(+ : a0, a1, a2, a3, a4, a5, a6, a7)
      for (int col = 0; col < lp; ++col) {
        a0 += tc[col] * f0r[col];
        a1 += tc[col] * f0i[col];
        a2 += ts[col] * f1r[col];
        a3 += ts[col] * f1i[col];
        a4 += tc[col] * f2r[col];
        a5 += tc[col] * f2i[col];
        a6 += ts[col] * f3r[col];
        a7 += ts[col] * f3i[col];
      }
      // rows[(u*8 + k)*h + r]: k = class*2 + (re, im)
      Real* rs = row_sums.data() + size_t(u) * 8 * h + r;
      rs[0 * h] = a0, rs[1 * h] = a1, rs[2 * h] = a2, rs[3 * h] = a3;
      rs[4 * h] = a4, rs[5 * h] = a5, rs[6 * h] = a6, rs[7 * h] = a7;
    }
  }

  // Separable samples, column pass: S_c[u][v] = Σ_rows T_c[u][row] · (cos|sin)(v y_row).
  for (int u = 0; u < nux_; ++u)
    for (int v = 0; v < nvy_; ++v) {
      const Real* __restrict yc = ty_cos_r_.data() + size_t(v) * h;
      const Real* __restrict ys = ty_sin_r_.data() + size_t(v) * h;
      const Real* __restrict t = row_sums.data() + size_t(u) * 8 * h;
      double b[8];
      for (int k = 0; k < 8; ++k) {
        const Real* __restrict ky = (k >= 4) ? ys : yc;  // ee, oe use cos(v y); eo, oo use sin(v y)
        const Real* __restrict tk = t + size_t(k) * h;
        Real sum = 0;
#pragma omp simd reduction(+ : sum)
        for (int r = 0; r < h; ++r) sum += ky[r] * tk[r];
        b[k] = sum;
      }
      for (int c = 0; c < 4; ++c) {
        double* sv = sep_d.data() + 2 * ((c * nux_ + u) * nvy_ + v);
        sv[0] = b[2 * c];
        sv[1] = b[2 * c + 1];
      }
    }

  out.overlaps.assign(num_overlaps_, cd(0, 0));
  for (int k = 0; k < nd; ++k) out.overlaps[dense_[k].overlap] += dense_[k].factor * cd(acc[2 * k], acc[2 * k + 1]);
  const int nx = int(sample_x_.size()), ny = int(sample_y_.size());
  out.samples.assign(size_t(nx) * ny, cd(0, 0));
  for (int ty = 0; ty < ny; ++ty)
    for (int tx = 0; tx < nx; ++tx) {
      const int u = sx_index_[tx], v = sy_index_[ty];
      cd e = 0;
      for (int c = 0; c < 4; ++c) {
        const int sx = c & 1, sy = c >> 1;
        const double sign = (sx ? sx_sign_[tx] : 1.0) * (sy ? sy_sign_[ty] : 1.0);
        const double* sv = sep_d.data() + 2 * ((c * nux_ + u) * nvy_ + v);
        e += sign * minus_i_pow(sx + sy) * cd(sv[0], sv[1]);
      }
      out.samples[ty * nx + tx] = sample_factor_ * e;
    }
}

template class PupilReadout<float>;
template class PupilReadout<double>;

}  // namespace sapps
