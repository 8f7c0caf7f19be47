#include "optics/pupil_readout.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <string>
#include <cmath>

#include "core/error.hpp"
#include "optics/pupil_readout_view.hpp"

namespace sapps {
namespace {

using cd = std::complex<double>;

// (−i)^k
cd minus_i_pow(int k) {
  static const cd table[4] = {cd(1, 0), cd(0, -1), cd(-1, 0), cd(0, 1)};
  return table[k & 3];
}

// Rows and tables are padded to 16 values: whole lanes for both the AVX2 (8) and AVX-512 (16) kernels.
int round_up16(int v) { return (v + 15) / 16 * 16; }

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
    padded_ += round_up16(row_len_[r]);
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

  for (const auto& k : dense_) dense_views_.push_back({k.cls, k.overlap, k.factor, k.weights.data()});

  // Separable point samples.
  sample_x_ = spec.sample_x;
  sample_y_ = spec.sample_y;
  std::vector<double> ux, vy;
  distinct_abs(sample_x_, ux, sx_index_, sx_sign_);
  distinct_abs(sample_y_, vy, sy_index_, sy_sign_);
  nux_ = int(ux.size());
  nvy_ = int(vy.size());
  for (int u = 0; u < nux_; ++u)
    if (ux[u] == 0) u_zero_ = u;
  const int hp = round_up16(half_);  // tables are padded with zeros to whole lanes
  tx_cos_.assign(size_t(nux_) * hp, Real(0));
  tx_sin_.assign(size_t(nux_) * hp, Real(0));
  for (int u = 0; u < nux_; ++u)
    for (int col = 0; col < half_; ++col) {
      tx_cos_[u * hp + col] = Real(std::cos(a * xq[col] * ux[u]));
      tx_sin_[u * hp + col] = Real(std::sin(a * xq[col] * ux[u]));
    }
  // Column-pass table, 8 values per row so that one row's 8 class sums meet their weights in one register.
  ty8_.assign(size_t(nvy_) * half_ * 8, Real(0));
  for (int v = 0; v < nvy_; ++v)
    for (int row = 0; row < half_; ++row)
      for (int k = 0; k < 8; ++k) {
        const double arg = a * xq[row] * vy[v];
        ty8_[(size_t(v) * half_ + row) * 8 + k] = Real(k < 4 ? std::cos(arg) : std::sin(arg));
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

ReadoutIsa detect_isa() {
  const char* forced = std::getenv("SAPPS_READOUT_ISA");
  if (forced && std::string(forced) == "avx2") return ReadoutIsa::avx2;
  __builtin_cpu_init();
  const bool avx512 = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
                      __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512bw");
  return avx512 ? ReadoutIsa::avx512 : ReadoutIsa::avx2;
}

std::atomic<int>& isa_choice() {
  static std::atomic<int> choice{int(detect_isa())};
  return choice;
}

}  // namespace

ReadoutIsa readout_isa() { return ReadoutIsa(isa_choice().load(std::memory_order_relaxed)); }

ReadoutIsa set_readout_isa(ReadoutIsa isa) { return ReadoutIsa(isa_choice().exchange(int(isa))); }

template <typename Real>
void PupilReadout<Real>::evaluate(const Real* screen, const Real* extra, const double* poly, ReadoutResult& out) const {
  ReadoutKernelView<Real> v;
  v.n = n_;
  v.half = half_;
  v.degree = degree_;
  v.num_dense = int(dense_views_.size());
  v.nux = nux_;
  v.nvy = nvy_;
  v.u_zero = u_zero_;
  v.screen_scale = screen_scale_;
  v.row_len = row_len_.data();
  v.row_offset = row_offset_.data();
  v.mask = mask_.data();
  v.dense = dense_views_.data();
  v.tx_cos = tx_cos_.data();
  v.tx_sin = tx_sin_.data();
  v.ty8 = ty8_.data();
  v.xpow = xpow_.data();
  v.ypow = ypow_.data();
  // Per-thread scratch, owned here so the kernel units allocate nothing.
  thread_local AlignedVector<Real> fields, row_sums;
  thread_local std::vector<double> dense_sums, sample_sums;
  fields.resize(size_t(12) * round_up16(half_));
  row_sums.resize(size_t(8) * nux_ * half_);  // the kernel writes every entry
  dense_sums.assign(2 * dense_views_.size(), 0.0);
  sample_sums.assign(size_t(8) * nux_ * nvy_, 0.0);
  const ReadoutScratch<Real> scratch{fields.data(), dense_sums.data(), row_sums.data(), sample_sums.data()};
  if (readout_isa() == ReadoutIsa::avx512) avx512::readout_kernel_entry(v, screen, extra, poly, scratch);
  else avx2::readout_kernel_entry(v, screen, extra, poly, scratch);

  out.overlaps.assign(num_overlaps_, cd(0, 0));
  for (size_t k = 0; k < dense_views_.size(); ++k)
    out.overlaps[dense_views_[k].overlap] += dense_views_[k].factor * cd(dense_sums[2 * k], dense_sums[2 * k + 1]);
  const int nx = int(sample_x_.size()), ny = int(sample_y_.size());
  out.samples.assign(size_t(nx) * ny, cd(0, 0));
  for (int ty = 0; ty < ny; ++ty)
    for (int tx = 0; tx < nx; ++tx) {
      const int u = sx_index_[tx], w = sy_index_[ty];
      cd e = 0;
      for (int c = 0; c < 4; ++c) {
        const int sx = c & 1, sy = c >> 1;
        const double sign = (sx ? sx_sign_[tx] : 1.0) * (sy ? sy_sign_[ty] : 1.0);
        const double* sv = sample_sums.data() + 2 * ((c * nux_ + u) * nvy_ + w);
        e += sign * minus_i_pow(sx + sy) * cd(sv[0], sv[1]);
      }
      out.samples[ty * nx + tx] = sample_factor_ * e;
    }
}

template class PupilReadout<float>;
template class PupilReadout<double>;

}  // namespace sapps
