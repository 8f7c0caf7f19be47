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
  ty_cos_.assign(size_t(nvy_) * half_, 0);
  ty_sin_.assign(size_t(nvy_) * half_, 0);
  for (int v = 0; v < nvy_; ++v)
    for (int row = 0; row < half_; ++row) {
      ty_cos_[v * half_ + row] = std::cos(a * xq[row] * vy[v]);
      ty_sin_[v * half_ + row] = std::sin(a * xq[row] * vy[v]);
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
}  // namespace

template <typename Real>
void PupilReadout<Real>::evaluate(const Real* screen, const Real* extra, const double* poly, ReadoutResult& out) const {
  const int h = half_, n = n_;
  const int hp = round_up8(h);
  const Real inv2pi = Real(screen_scale_ / (2 * M_PI));
  // Row scratch: phases in turns of the 4 mirror pixels, the 4 folded fields (re, im), polynomial parts.
  thread_local AlignedVector<Real> scratch;
  scratch.resize(size_t(16) * hp);
  Real* t[4];
  Real* fre[4];
  Real* fim[4];
  for (int c = 0; c < 4; ++c) {
    t[c] = scratch.data() + c * hp;
    fre[c] = scratch.data() + (4 + 2 * c) * hp;
    fim[c] = scratch.data() + (5 + 2 * c) * hp;
  }
  Real* even_p = scratch.data() + 12 * hp;
  Real* odd_p = scratch.data() + 13 * hp;
  Real* even_m = scratch.data() + 14 * hp;
  Real* odd_m = scratch.data() + 15 * hp;

  const int nd = int(dense_.size());
  thread_local std::vector<double> acc, sep;
  acc.assign(2 * size_t(nd) * kLanes, 0.0);                 // [k][re/im][lane]
  const int ns = 4 * nux_ * nvy_;
  sep.assign(2 * size_t(ns) * kLanes, 0.0);                 // [cls][u][v][re/im][lane]
  thread_local AlignedVector<Real> row_sums;
  row_sums.resize(8 * size_t(nux_) * kLanes);                // [u][8 sums][lane]
  const int np = degree_ + 1;
  Real cy_p[16], cy_m[16];

  for (int r = 0; r < h; ++r) {
    const int len = row_len_[r];
    if (len == 0) continue;
    const int lp = round_up8(len);  // padded columns carry mask 0 and phase 0
    const int iy_p = h + r, iy_m = h - 1 - r;
    const Real* mask = mask_.data() + row_offset_[r];

    // Mirror surface polynomial in turns, split into even and odd parts in x, for +y and -y.
    for (int col = 0; col < lp; ++col) even_p[col] = odd_p[col] = even_m[col] = odd_m[col] = Real(0);
    if (poly) {
      for (int ia = 0; ia < np; ++ia) {
        double cp = 0, cm = 0;
        for (int ib = 0; ib < np; ++ib) {
          const double term = poly[ia * np + ib] * ypow_[ib * h + r];
          cp += term;
          cm += (ib & 1) ? -term : term;
        }
        cy_p[ia] = Real(cp);
        cy_m[ia] = Real(cm);
      }
      for (int ia = 0; ia < np; ++ia) {
        const Real* xp = xpow_.data() + ia * hp;
        const Real cp = cy_p[ia], cm = cy_m[ia];
        Real* ep = (ia & 1) ? odd_p : even_p;
        Real* em = (ia & 1) ? odd_m : even_m;
#pragma omp simd
        for (int col = 0; col < lp; ++col) {
          ep[col] += cp * xp[col];
          em[col] += cm * xp[col];
        }
      }
    }
    // Phase in turns at (+x,+y), (−x,+y), (+x,−y), (−x,−y).
#pragma omp simd
    for (int col = 0; col < lp; ++col) {
      t[0][col] = even_p[col] + odd_p[col];
      t[1][col] = even_p[col] - odd_p[col];
      t[2][col] = even_m[col] + odd_m[col];
      t[3][col] = even_m[col] - odd_m[col];
    }
    for (const Real* map : {screen, extra}) {
      if (!map) continue;
      const Real* pp = map + iy_p * n + h;
      const Real* mp = map + iy_p * n + h - 1;
      const Real* pm = map + iy_m * n + h;
      const Real* mm = map + iy_m * n + h - 1;
#pragma omp simd
      for (int col = 0; col < len; ++col) {
        t[0][col] += pp[col] * inv2pi;
        t[1][col] += mp[-col] * inv2pi;
        t[2][col] += pm[col] * inv2pi;
        t[3][col] += mm[-col] * inv2pi;
      }
    }
    // Field at the four mirror pixels, folded into parity classes.
#pragma omp simd
    for (int col = 0; col < lp; ++col) {
      Real s0, c0, s1, c1, s2, c2, s3, c3;
      sincos_turns(t[0][col], s0, c0);
      sincos_turns(t[1][col], s1, c1);
      sincos_turns(t[2][col], s2, c2);
      sincos_turns(t[3][col], s3, c3);
      const Real m = mask[col];
      fre[0][col] = m * (c0 + c1 + c2 + c3);
      fim[0][col] = m * (s0 + s1 + s2 + s3);
      fre[1][col] = m * (c0 - c1 + c2 - c3);
      fim[1][col] = m * (s0 - s1 + s2 - s3);
      fre[2][col] = m * (c0 + c1 - c2 - c3);
      fim[2][col] = m * (s0 + s1 - s2 - s3);
      fre[3][col] = m * (c0 - c1 - c2 + c3);
      fim[3][col] = m * (s0 - s1 - s2 + s3);
    }
    // Dense kernels (fibre modes): lane sums over the row, added to double lanes.
    for (int k = 0; k < nd; ++k) {
      const DenseKernel& kern = dense_[k];
      const Real* w = kern.weights.data() + row_offset_[r];
      const Real* er = fre[kern.cls];
      const Real* ei = fim[kern.cls];
      Real sr[kLanes] = {}, si[kLanes] = {};
      for (int c0 = 0; c0 < lp; c0 += kLanes) {
#pragma omp simd
        for (int l = 0; l < kLanes; ++l) {
          sr[l] += w[c0 + l] * er[c0 + l];
          si[l] += w[c0 + l] * ei[c0 + l];
        }
      }
      double* a = acc.data() + 2 * kLanes * k;
#pragma omp simd
      for (int l = 0; l < kLanes; ++l) {
        a[l] += sr[l];
        a[kLanes + l] += si[l];
      }
    }
    // Separable samples: lane-wise row pass over distinct |x|, then the column pass.
    for (int u = 0; u < nux_; ++u) {
      const Real* tc = tx_cos_.data() + u * hp;
      const Real* ts = tx_sin_.data() + u * hp;
      const Real* __restrict ee_r = fre[0];
      const Real* __restrict ee_i = fim[0];
      const Real* __restrict oe_r = fre[1];
      const Real* __restrict oe_i = fim[1];
      const Real* __restrict eo_r = fre[2];
      const Real* __restrict eo_i = fim[2];
      const Real* __restrict oo_r = fre[3];
      const Real* __restrict oo_i = fim[3];
      Real a[8][kLanes] = {};  // local, so the sums stay in registers
      for (int c0 = 0; c0 < lp; c0 += kLanes) {
#pragma omp simd
        for (int l = 0; l < kLanes; ++l) {
          const int col = c0 + l;
          a[0][l] += tc[col] * ee_r[col];
          a[1][l] += tc[col] * ee_i[col];
          a[2][l] += ts[col] * oe_r[col];
          a[3][l] += ts[col] * oe_i[col];
          a[4][l] += tc[col] * eo_r[col];
          a[5][l] += tc[col] * eo_i[col];
          a[6][l] += ts[col] * oo_r[col];
          a[7][l] += ts[col] * oo_i[col];
        }
      }
      Real* rs = row_sums.data() + 8 * kLanes * u;
      for (int i = 0; i < 8; ++i)
        for (int l = 0; l < kLanes; ++l) rs[i * kLanes + l] = a[i][l];
    }
    for (int u = 0; u < nux_; ++u) {
      const Real* rs = row_sums.data() + 8 * kLanes * u;
      for (int v = 0; v < nvy_; ++v) {
        const double yc = ty_cos_[v * h + r], ys = ty_sin_[v * h + r];
        // class order ee, oe, eo, oo; the y kernel is cos for even-y classes, sin for odd-y ones
        const double ky[4] = {yc, yc, ys, ys};
        for (int c = 0; c < 4; ++c) {
          double* s = sep.data() + 2 * kLanes * ((c * nux_ + u) * nvy_ + v);
          const Real* re = rs + 2 * c * kLanes;
          const Real* im = rs + (2 * c + 1) * kLanes;
#pragma omp simd
          for (int l = 0; l < kLanes; ++l) {
            s[l] += ky[c] * re[l];
            s[kLanes + l] += ky[c] * im[l];
          }
        }
      }
    }
  }

  auto lane_sum = [](const double* v) {
    double s = 0;
    for (int l = 0; l < kLanes; ++l) s += v[l];
    return s;
  };
  out.overlaps.assign(num_overlaps_, cd(0, 0));
  for (int k = 0; k < nd; ++k) {
    const double* a = acc.data() + 2 * kLanes * k;
    out.overlaps[dense_[k].overlap] += dense_[k].factor * cd(lane_sum(a), lane_sum(a + kLanes));
  }
  const int nx = int(sample_x_.size()), ny = int(sample_y_.size());
  out.samples.assign(size_t(nx) * ny, cd(0, 0));
  for (int ty = 0; ty < ny; ++ty)
    for (int tx = 0; tx < nx; ++tx) {
      const int u = sx_index_[tx], v = sy_index_[ty];
      cd e = 0;
      for (int c = 0; c < 4; ++c) {
        const int sx = c & 1, sy = c >> 1;
        const double sign = (sx ? sx_sign_[tx] : 1.0) * (sy ? sy_sign_[ty] : 1.0);
        const double* s = sep.data() + 2 * kLanes * ((c * nux_ + u) * nvy_ + v);
        e += sign * minus_i_pow(sx + sy) * cd(lane_sum(s), lane_sum(s + kLanes));
      }
      out.samples[ty * nx + tx] = sample_factor_ * e;
    }
}

template class PupilReadout<float>;
template class PupilReadout<double>;

}  // namespace sapps
