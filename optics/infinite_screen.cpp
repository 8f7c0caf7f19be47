#include "optics/infinite_screen.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <new>
#include <string>

#if defined(__AVX__) && defined(__FMA__)
#include <immintrin.h>
#endif

#include "core/error.hpp"
#include "optics/von_karman.hpp"

namespace sapps {

// =============================================================================================
// Model
// =============================================================================================

namespace {

// ---------------------------------------------------------------------------------------------
// Dense kernels of the model. Eigen's blocked LLT / triangular solves / GEMM heap-allocate their
// packing blocks when these exceed EIGEN_STACK_ALLOCATION_LIMIT (128 KiB); glibc hands such blocks
// back to the OS on free, so every call page-faults them in again, which on this project's VMs
// cost more than the arithmetic. These kernels call Eigen's kernels on tiles whose packing
// (depth ≤ kPanel by ≤ kTile rows or columns, ≤ 123 KiB) stays on the stack.
constexpr int kPanel = 96;  // block width of the factorisation
constexpr int kTile = 128;  // rows/columns of one GEMM tile
constexpr int kSolveRows = 120;

using MapD = Eigen::Map<Eigen::MatrixXd, 0, Eigen::OuterStride<>>;
using ConstMapD = Eigen::Map<const Eigen::MatrixXd, 0, Eigen::OuterStride<>>;

// Right-looking blocked Cholesky, lower, in place, of the leading `cols` columns of the symmetric
// N×N matrix held in the lower triangle of K (column-major, leading dimension N): afterwards
// K[:, 0:cols] holds [L11; L21] and the trailing block K[cols:, cols:] holds the Schur complement
// K22 - L21 L21ᵀ (lower triangle). Returns false if a pivot block is not positive definite.
bool partial_cholesky(double* K, int N, int cols) {
  MapD M(K, N, N, Eigen::OuterStride<>(N));
  for (int k0 = 0, kb = 0; k0 < cols; k0 += kb) {
    kb = std::min(kPanel, cols - k0);
    auto D = M.block(k0, k0, kb, kb);
    Eigen::LLT<Eigen::Ref<Eigen::MatrixXd, 0, Eigen::OuterStride<>>> llt(D);  // in place, small
    if (llt.info() != Eigen::Success) return false;
    const int r0 = k0 + kb;
    for (int i0 = r0; i0 < N; i0 += kTile) {  // panel: P := P D^-T
      auto P = M.block(i0, k0, std::min(kTile, N - i0), kb);
      D.transpose().triangularView<Eigen::Upper>().solveInPlace<Eigen::OnTheRight>(P);
    }
    for (int j0 = r0; j0 < N; j0 += kTile) {  // trailing lower tiles: T -= P_i P_jᵀ
      const int jb = std::min(kTile, N - j0);
      const auto Pj = M.block(j0, k0, jb, kb);
      M.block(j0, j0, jb, jb).selfadjointView<Eigen::Lower>().rankUpdate(Pj, -1.0);  // diagonal tile
      for (int i0 = j0 + jb; i0 < N; i0 += kTile) {
        const int ib = std::min(kTile, N - i0);
        M.block(i0, j0, ib, jb).noalias() -= M.block(i0, k0, ib, kb) * Pj.transpose();
      }
    }
  }
  return true;
}

// X := X L⁻¹ in place, X rows×n (column-major, leading dimension ldx), L lower n×n (ldl):
// block columns of X from the last, X_j = (X_j - Σ_{i>j} X_i L_ij) L_jj⁻¹.
void solve_right_lower(double* X, int rows, int ldx, const double* L, int n, int ldl) {
  MapD Xm(X, rows, n, Eigen::OuterStride<>(ldx));
  ConstMapD Lm(L, n, n, Eigen::OuterStride<>(ldl));
  for (int j0 = ((n - 1) / kPanel) * kPanel; j0 >= 0; j0 -= kPanel) {
    const int kb = std::min(kPanel, n - j0);
    for (int r = 0; r < rows; r += kSolveRows) {
      const int rb = std::min(kSolveRows, rows - r);
      auto Xj = Xm.block(r, j0, rb, kb);
      for (int i0 = j0 + kb; i0 < n; i0 += kTile) {
        const int ib = std::min(kTile, n - i0);
        Xj.noalias() -= Xm.block(r, i0, rb, ib) * Lm.block(i0, j0, ib, kb);
      }
      Lm.block(j0, j0, kb, kb).triangularView<Eigen::Lower>().solveInPlace<Eigen::OnTheRight>(Xj);
    }
  }
}

}  // namespace

InfiniteScreenModel::InfiniteScreenModel(const Grid& grid, double L0, uint64_t stencil_seed, double extra_pixel_p)
    : grid_(grid), L0_(L0) {
  const int n = grid.n;
  if (n < 4) throw InputError("InfiniteScreenModel: grid needs n >= 4, got " + std::to_string(n));
  if (!(grid.delta > 0) || !std::isfinite(grid.delta))
    throw InputError("InfiniteScreenModel: grid spacing must be positive, got " + std::to_string(grid.delta));
  if (!(L0 > 0) || !std::isfinite(L0))
    throw InputError("InfiniteScreenModel: outer scale L0 must be positive and finite, got " + std::to_string(L0));
  if (!(extra_pixel_p > 0) || !(extra_pixel_p <= 1))
    throw InputError("InfiniteScreenModel: extra_pixel_p must be in (0, 1], got " + std::to_string(extra_pixel_p));

  // Stencil: columns n-1 and n-2, plus per row one pixel at distance d = (Geometric(p) + 1) mod n
  // from the entering edge (the reference: p = 0.5); d < 2 (a wrap onto the two full columns,
  // probability ~(1-p)^(n-2)) is redrawn.
  Rng rng(stencil_seed, 0x5712C11);
  extra_column_.resize(n);
  for (int iy = 0; iy < n; ++iy) {
    int64_t d;
    do d = (rng.geometric(extra_pixel_p) + 1) % n;
    while (d < 2);
    extra_column_[iy] = n - 1 - int(d);
  }

  // Points: the stencil z (3n: column n-1, column n-2, the extra pixels) and then the new column
  // x (n, at column n), each block in row order. Covariances depend only on the integer offsets
  // (|dx|, |dy|): tabulated for r0 = 1 m over the |dx| that occur between the columns used and
  // all |dy| < n, symmetric in (dx, dy).
  const int nz = 3 * n, N = nz + n;
  std::vector<int> px(N);
  for (int iy = 0; iy < n; ++iy) {
    px[iy] = n - 1;
    px[n + iy] = n - 2;
    px[2 * n + iy] = extra_column_[iy];
    px[nz + iy] = n;
  }
  std::vector<char> column_used(n + 1, 0), dx_used(n + 1, 0);
  for (int c : px) column_used[c] = 1;
  std::vector<int> used;
  for (int c = 0; c <= n; ++c)
    if (column_used[c]) used.push_back(c);
  for (size_t a = 0; a < used.size(); ++a)
    for (size_t b = a; b < used.size(); ++b) dx_used[used[b] - used[a]] = 1;
  const VonKarman unit(1.0, L0);
  LargeBuffer table_storage(sizeof(double) * size_t(n + 1) * n);
  double* table = table_storage.as<double>();
  std::vector<double> radii(n), values(n);
  std::vector<int> todo(n);
  for (int dx = 0; dx <= n; ++dx) {
    if (!dx_used[dx]) continue;
    int count = 0;
    for (int dy = 0; dy < n; ++dy) {
      if (dy < dx && dx < n && dx_used[dy]) {  // (dy, dx) is done already
        table[size_t(dx) * n + dy] = table[size_t(dy) * n + dx];
        continue;
      }
      todo[count] = dy;
      radii[count++] = grid.delta * std::sqrt(double(dx) * dx + double(dy) * dy);
    }
    unit.covariances(radii.data(), size_t(count), values.data());
    for (int k = 0; k < count; ++k) table[size_t(dx) * n + todo[k]] = values[k];
  }

  // The joint covariance of [z; x] (lower triangle, column-major). A partial Cholesky over the z
  // columns gives L11 (C_zz = L11 L11ᵀ), L21 = C_xz L11^-T and in the trailing block the innovation
  // covariance Σ = C_xx - L21 L21ᵀ = C_xx - A C_zx; then A = C_xz C_zz⁻¹ = L21 L11⁻¹.
  LargeBuffer K_storage(sizeof(double) * size_t(N) * N);
  double* K = K_storage.as<double>();
  for (int q = 0; q < N; ++q) {
    const int yq = q % n;
    double* col = K + size_t(q) * N;
    for (int p = q; p < N; ++p) col[p] = table[size_t(std::abs(px[p] - px[q])) * n + std::abs(p % n - yq)];
  }
  if (!partial_cholesky(K, N, nz))
    throw Error("InfiniteScreenModel: the stencil covariance is not positive definite (n = " + std::to_string(n) +
                ", L0 = " + std::to_string(L0) + ")");
  bind_views(true);
  double* A = const_cast<double*>(A_d_.data());
  for (int q = 0; q < nz; ++q) std::memcpy(A + size_t(q) * n, K + size_t(q) * N + nz, sizeof(double) * n);
  solve_right_lower(A, n, n, K, nz, N);

  // B lower triangular with B Bᵀ = Σ, as the reference's construction: Σ = U S Uᵀ (negative
  // rounding eigenvalues clamped to 0) and QR of S^½ Uᵀ = Q R: B = Rᵀ. (Σ's Cholesky factor is
  // the same matrix up to the signs of its columns; the signs come from the QR.)
  LargeBuffer sigma_storage(sizeof(double) * size_t(n) * n);
  Eigen::Map<Eigen::MatrixXd> sigma(sigma_storage.as<double>(), n, n);
  sigma = MapD(K + size_t(nz) * N + nz, n, n, Eigen::OuterStride<>(N)).triangularView<Eigen::Lower>();
  sigma.triangularView<Eigen::StrictlyUpper>() = sigma.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(sigma);
  if (eig.info() != Eigen::Success) throw Error("InfiniteScreenModel: eigen-decomposition of the innovation covariance failed");
  min_eig_ = eig.eigenvalues().minCoeff();
  const Eigen::VectorXd root = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  sigma.noalias() = root.asDiagonal() * eig.eigenvectors().transpose();  // reuses the pages
  Eigen::HouseholderQR<Eigen::Ref<Eigen::MatrixXd>> qr(sigma);            // in place
  Eigen::Map<Eigen::MatrixXd> B(const_cast<double*>(B_d_.data()), n, n);
  B = qr.matrixQR().triangularView<Eigen::Upper>().transpose();

  Eigen::Map<Eigen::MatrixXf>(const_cast<float*>(A_f_.data()), n, nz) = A_d_.cast<float>();
  Eigen::Map<Eigen::MatrixXf>(const_cast<float*>(B_f_.data()), n, n) = B_d_.cast<float>();
}

namespace {
size_t round_up64(size_t bytes) { return (bytes + 63) / 64 * 64; }
}  // namespace

void InfiniteScreenModel::bind_views(bool allocate) {
  const int n = grid_.n, nz = 3 * n;
  const size_t a_d = round_up64(sizeof(double) * size_t(n) * nz), b_d = round_up64(sizeof(double) * size_t(n) * n);
  const size_t a_f = round_up64(sizeof(float) * size_t(n) * nz), b_f = round_up64(sizeof(float) * size_t(n) * n);
  if (allocate && storage_.bytes() != a_d + b_d + a_f + b_f) storage_ = LargeBuffer(a_d + b_d + a_f + b_f);
  if (storage_.bytes() != a_d + b_d + a_f + b_f) {  // moved from a moved-from model: empty views
    new (&A_d_) View<double>(nullptr, 0, 0);
    new (&B_d_) View<double>(nullptr, 0, 0);
    new (&A_f_) View<float>(nullptr, 0, 0);
    new (&B_f_) View<float>(nullptr, 0, 0);
    return;
  }
  char* base = storage_.as<char>();
  new (&A_d_) View<double>(reinterpret_cast<const double*>(base), n, nz);
  new (&B_d_) View<double>(reinterpret_cast<const double*>(base + a_d), n, n);
  new (&A_f_) View<float>(reinterpret_cast<const float*>(base + a_d + b_d), n, nz);
  new (&B_f_) View<float>(reinterpret_cast<const float*>(base + a_d + b_d + a_f), n, n);
}

InfiniteScreenModel::InfiniteScreenModel(const InfiniteScreenModel& o)
    : grid_(o.grid_), L0_(o.L0_), extra_column_(o.extra_column_), storage_(o.storage_), min_eig_(o.min_eig_) {
  bind_views(false);
}

InfiniteScreenModel& InfiniteScreenModel::operator=(const InfiniteScreenModel& o) {
  if (this != &o) *this = InfiniteScreenModel(o);
  return *this;
}

// A moved buffer keeps its address: the views are re-pointed at the same memory.
InfiniteScreenModel::InfiniteScreenModel(InfiniteScreenModel&& o) noexcept
    : grid_(o.grid_), L0_(o.L0_), extra_column_(std::move(o.extra_column_)), storage_(std::move(o.storage_)),
      min_eig_(o.min_eig_) {
  bind_views(false);
}

InfiniteScreenModel& InfiniteScreenModel::operator=(InfiniteScreenModel&& o) noexcept {
  if (this != &o) {
    grid_ = o.grid_;
    L0_ = o.L0_;
    extra_column_ = std::move(o.extra_column_);
    storage_ = std::move(o.storage_);
    min_eig_ = o.min_eig_;
    bind_views(false);
  }
  return *this;
}

template <>
const InfiniteScreenModel::View<double>& InfiniteScreenModel::A_as<double>() const {
  return A_d_;
}
template <>
const InfiniteScreenModel::View<float>& InfiniteScreenModel::A_as<float>() const {
  return A_f_;
}
template <>
const InfiniteScreenModel::View<double>& InfiniteScreenModel::B_as<double>() const {
  return B_d_;
}
template <>
const InfiniteScreenModel::View<float>& InfiniteScreenModel::B_as<float>() const {
  return B_f_;
}

// =============================================================================================
// Kernels: weighted sums of columns written transposed (column-major in, row-major out)
// =============================================================================================
namespace {

// out[iy*n + j] = Σ_{t<taps} w[t] · cols[j + t][iy], for j, iy in [0, n). cols has n + taps - 1
// entries. Tiles of W×W (W = SIMD width) are summed in registers and transposed on the way out.
template <class Real>
void columns_to_rows_scalar(const Real* const* cols, const Real* w, int taps, int n, Real* out, int j0, int j1, int i0,
                            int i1) {
  for (int iy = i0; iy < i1; ++iy)
    for (int j = j0; j < j1; ++j) {
      Real s = 0;
      for (int t = 0; t < taps; ++t) s += w[t] * cols[j + t][iy];
      out[size_t(iy) * n + j] = s;
    }
}
// taps == 1 with weight 1: an exact transpose.
template <class Real>
void transpose_scalar(const Real* const* cols, int n, Real* out, int j0, int j1, int i0, int i1) {
  for (int iy = i0; iy < i1; ++iy)
    for (int j = j0; j < j1; ++j) out[size_t(iy) * n + j] = cols[j][iy];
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

template <bool kTranspose>
void columns_to_rows_avx(const float* const* cols, const float* w, int taps, int n, float* out) {
  const int nb = n / 8 * 8;
  const size_t stride = size_t(n);
  for (int i0 = 0; i0 < nb; i0 += 8)
    for (int j0 = 0; j0 < nb; j0 += 8) {
      __m256 r[8];
      for (int j = 0; j < 8; ++j) {
        if constexpr (kTranspose) {
          r[j] = _mm256_loadu_ps(cols[j0 + j] + i0);
        } else {
          __m256 s = _mm256_mul_ps(_mm256_set1_ps(w[0]), _mm256_loadu_ps(cols[j0 + j] + i0));
          for (int t = 1; t < taps; ++t)
            s = _mm256_fmadd_ps(_mm256_set1_ps(w[t]), _mm256_loadu_ps(cols[j0 + j + t] + i0), s);
          r[j] = s;
        }
      }
      transpose8_store(r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], out + size_t(i0) * stride + j0, stride);
    }
  // Remainders (n not a multiple of 8).
  if (nb < n) {
    if constexpr (kTranspose) {
      transpose_scalar(cols, n, out, nb, n, 0, n);
      transpose_scalar(cols, n, out, 0, nb, nb, n);
    } else {
      columns_to_rows_scalar(cols, w, taps, n, out, nb, n, 0, n);
      columns_to_rows_scalar(cols, w, taps, n, out, 0, nb, nb, n);
    }
  }
}

template <bool kTranspose>
void columns_to_rows_avx(const double* const* cols, const double* w, int taps, int n, double* out) {
  const int nb = n / 4 * 4;
  const size_t stride = size_t(n);
  for (int i0 = 0; i0 < nb; i0 += 4)
    for (int j0 = 0; j0 < nb; j0 += 4) {
      __m256d r[4];
      for (int j = 0; j < 4; ++j) {
        if constexpr (kTranspose) {
          r[j] = _mm256_loadu_pd(cols[j0 + j] + i0);
        } else {
          __m256d s = _mm256_mul_pd(_mm256_set1_pd(w[0]), _mm256_loadu_pd(cols[j0 + j] + i0));
          for (int t = 1; t < taps; ++t)
            s = _mm256_fmadd_pd(_mm256_set1_pd(w[t]), _mm256_loadu_pd(cols[j0 + j + t] + i0), s);
          r[j] = s;
        }
      }
      transpose4_store(r[0], r[1], r[2], r[3], out + size_t(i0) * stride + j0, stride);
    }
  if (nb < n) {
    if constexpr (kTranspose) {
      transpose_scalar(cols, n, out, nb, n, 0, n);
      transpose_scalar(cols, n, out, 0, nb, nb, n);
    } else {
      columns_to_rows_scalar(cols, w, taps, n, out, nb, n, 0, n);
      columns_to_rows_scalar(cols, w, taps, n, out, 0, nb, nb, n);
    }
  }
}
#endif

template <class Real>
void columns_to_rows(const Real* const* cols, const Real* w, int taps, int n, Real* out) {
#if defined(__AVX__) && defined(__FMA__)
  columns_to_rows_avx<false>(cols, w, taps, n, out);
#else
  columns_to_rows_scalar(cols, w, taps, n, out, 0, n, 0, n);
#endif
}
template <class Real>
void transpose_columns(const Real* const* cols, int n, Real* out) {
#if defined(__AVX__) && defined(__FMA__)
  columns_to_rows_avx<true>(cols, nullptr, 1, n, out);
#else
  transpose_scalar(cols, n, out, 0, n, 0, n);
#endif
}

// out[j] = Σ_t w[t] · r[clamp(j + off + t)], j in [0, n), clamp to [0, n-1] ('nearest').
template <class Real, int kTaps>
void interpolate_row(const Real* r, int n, int off, const Real* w, Real* out) {
  auto at = [&](int i) { return r[i < 0 ? 0 : (i >= n ? n - 1 : i)]; };
  const int lo = std::max(0, -off);                    // first j with every tap inside
  const int hi = std::min(n, n - (kTaps - 1) - off);  // one past the last such j
  for (int j = 0; j < lo; ++j) {
    Real s = 0;
    for (int t = 0; t < kTaps; ++t) s += w[t] * at(j + off + t);
    out[j] = s;
  }
  const Real* base = r + off;
  for (int j = lo; j < hi; ++j) {  // vectorises: fixed taps, contiguous
    Real s = w[0] * base[j];
    for (int t = 1; t < kTaps; ++t) s += w[t] * base[j + t];
    out[j] = s;
  }
  for (int j = std::max(hi, lo); j < n; ++j) {
    Real s = 0;
    for (int t = 0; t < kTaps; ++t) s += w[t] * at(j + off + t);
    out[j] = s;
  }
}

// scipy.ndimage's order-5 interpolation weights for the 6 knots floor(x)-2 .. floor(x)+3
// (ni_splines.c, get_spline_interpolation_weights), x = fractional part in [0, 1).
void spline5_weights(double x, double* w) {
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
void cubic_weights(double x, double* w) {
  const double x2 = x * x, x3 = x2 * x;
  w[0] = -0.5 * x3 + x2 - 0.5 * x;
  w[1] = 1.5 * x3 - 2.5 * x2 + 1.0;
  w[2] = -1.5 * x3 + 2.0 * x2 + 0.5 * x;
  w[3] = 0.5 * x3 - 0.5 * x2;
}

// Poles of the quintic B-spline prefilter (ni_splines.c).
constexpr double kSplinePoles[2] = {-0.430575347099973791851434783493520110, -0.043096288203264653822712376822550182};
constexpr int kSplinePad = 12;  // scipy pads 12 px by edge replication for mode 'nearest'

// In-place IIR prefilter of m columns of n rows (column-major, column c at coef + c·n), with
// scipy's mirror initialisation (ni_splines.c), one pole at a time. The loops run over rows, so
// they vectorise.
template <class Real>
void spline5_prefilter(Real* coef, int m, int n) {
  const int rows = n;
  auto col = [&](int c) { return coef + size_t(c) * n; };
  for (const double zd : kSplinePoles) {
    const Real z = Real(zd);
    // Causal initialisation (_init_causal_mirror): c0 = (c0 + z^(m-1) c_{m-1} +
    // Σ_{i=1}^{m-2} z^i (c_i + z^(m-1) c_{m-1-i})) / (1 - z^(2(m-1))). Terms below 1e-20 are dropped.
    const double zn1 = std::pow(zd, m - 1);
    const Real zn1r = Real(zn1);
    Real* c0 = col(0);
    const Real* cl = col(m - 1);
    for (int iy = 0; iy < rows; ++iy) c0[iy] += zn1r * cl[iy];
    double zi = zd;
    for (int i = 1; i < m - 1 && std::abs(zi) > 1e-20; ++i, zi *= zd) {
      const Real zr = Real(zi);
      const Real* ci = col(i);
      const Real* cm = col(m - 1 - i);
      for (int iy = 0; iy < rows; ++iy) c0[iy] += zr * (ci[iy] + zn1r * cm[iy]);
    }
    const Real norm = Real(1.0 / (1.0 - zn1 * zn1));
    for (int iy = 0; iy < rows; ++iy) c0[iy] *= norm;
    // Causal pass, then anti-causal initialisation (_init_anticausal_mirror) and pass. In blocks of
    // kBlock rows whose running value stays in registers (the loads of c[i-1] would otherwise
    // dominate), wide enough to hide the FMA latency of the recursion.
    constexpr int kBlock = 64 / sizeof(Real) * 4;  // 4 cache lines = 8 AVX vectors
    const Real k = Real(zd / (zd * zd - 1.0));
    for (int b0 = 0; b0 < rows; b0 += kBlock) {
      if (rows - b0 >= kBlock) {
        using Block = Eigen::Array<Real, kBlock, 1>;
        using BlockMap = Eigen::Map<Block, Eigen::Unaligned>;
        Block run = BlockMap(col(0) + b0);
        for (int i = 1; i < m; ++i) {
          BlockMap ci(col(i) + b0);
          run = ci + z * run;
          ci = run;
        }
        // run = c[m-1] (causal); c[m-1] = (z c[m-2] + c[m-1]) k.
        {
          run = (z * BlockMap(col(m - 2) + b0) + run) * k;
          BlockMap(col(m - 1) + b0) = run;
        }
        for (int i = m - 2; i >= 0; --i) {
          BlockMap ci(col(i) + b0);
          run = z * (run - ci);
          ci = run;
        }
      } else {
        const int w = rows - b0;
        for (int i = 1; i < m; ++i) {
          Real* ci = col(i) + b0;
          const Real* cp = col(i - 1) + b0;
          for (int l = 0; l < w; ++l) ci[l] += z * cp[l];
        }
        {
          Real* cl2 = col(m - 1) + b0;
          const Real* cp = col(m - 2) + b0;
          for (int l = 0; l < w; ++l) cl2[l] = (z * cp[l] + cl2[l]) * k;
        }
        for (int i = m - 2; i >= 0; --i) {
          Real* ci = col(i) + b0;
          const Real* cn = col(i + 1) + b0;
          for (int l = 0; l < w; ++l) ci[l] = z * (cn[l] - ci[l]);
        }
      }
    }
  }
}

}  // namespace

// =============================================================================================
// State
// =============================================================================================

template <class Real>
InfiniteScreen<Real>::InfiniteScreen(const InfiniteScreenModel& model, const StaticScreenGenerator& generator, double r0,
                                     ShiftInterpolation interpolation)
    : model_(&model), generator_(&generator), r0_(r0), interpolation_(interpolation), n_(model.n()) {
  if (!(r0 > 0) || !std::isfinite(r0))
    throw InputError("InfiniteScreen: r0 must be positive and finite, got " + std::to_string(r0));
  const Grid& a = model.grid();
  const Grid& b = generator.grid();
  if (a.n != b.n || a.delta != b.delta)
    throw InputError("InfiniteScreen: the model's grid (n = " + std::to_string(a.n) + ", delta = " +
                     std::to_string(a.delta) + ") differs from the generator's (n = " + std::to_string(b.n) +
                     ", delta = " + std::to_string(b.delta) + ")");
  if (model.L0() != generator.L0())
    throw InputError("InfiniteScreen: the model's L0 (" + std::to_string(model.L0()) + ") differs from the generator's (" +
                     std::to_string(generator.L0()) + ")");
  noise_scale_ = std::pow(r0, -5.0 / 6.0);
  const size_t nn = size_t(n_) * n_;
  ring_.assign(2 * nn, Real(0));
  out_.assign(nn, Real(0));
  coeffs_.assign(size_t(n_ + 2 * kSplinePad) * n_, Real(0));
  stencil_.assign(3 * size_t(n_), Real(0));
  noise_.assign(n_, Real(0));
  innovation_.assign(n_, Real(0));
  pointers_.assign(n_ + 8, nullptr);
  dirty_ = false;  // flat screen, flat output
}

template <class Real>
InfiniteScreen<Real>::InfiniteScreen(const InfiniteScreenModel& model, const StaticScreenGenerator& generator, double r0,
                                     const double* initial_screen, ShiftInterpolation interpolation)
    : InfiniteScreen(model, generator, r0, interpolation) {
  set_screen(initial_screen);
}

template <class Real>
void InfiniteScreen<Real>::reset(Rng& rng) {
  // Generate straight into the output buffer: it is also the unshifted phase.
  generator_->generate(rng, r0_, out_.data());
  const int n = n_;
  for (int iy = 0; iy < n; ++iy) {
    Real* r = ring_.data() + size_t(iy) * 2 * n;
    std::memcpy(r, out_.data() + size_t(iy) * n, sizeof(Real) * n);
    std::memcpy(r + n, r, sizeof(Real) * n);
  }
  head_ = 0;
  t_ = shift_px_ = 0;
  extruded_ = 0;
  dirty_ = false;
  coeffs_valid_ = false;
}

template <class Real>
void InfiniteScreen<Real>::set_screen(const double* phase) {
  if (!phase) throw InputError("InfiniteScreen::set_screen: null screen");
  const int n = n_;
  for (int iy = 0; iy < n; ++iy) {
    Real* r = ring_.data() + size_t(iy) * 2 * n;
    for (int ix = 0; ix < n; ++ix) r[ix] = r[ix + n] = out_[size_t(iy) * n + ix] = Real(phase[size_t(iy) * n + ix]);
  }
  head_ = 0;
  t_ = shift_px_ = 0;
  extruded_ = 0;
  dirty_ = false;
  coeffs_valid_ = false;
}

template <class Real>
void InfiniteScreen<Real>::extrude_one(Rng& rng) {
  const int n = n_;
  using Vec = Eigen::Matrix<Real, Eigen::Dynamic, 1>;
  using VecMap = Eigen::Map<Vec, Eigen::Aligned64>;
  // Stencil z = [column n-1; column n-2; extra pixels], gathered row by row.
  const int* extra = model_->extra_column().data();
  Real* z = stencil_.data();
  for (int iy = 0; iy < n; ++iy) {
    const Real* r = row(iy);
    z[iy] = r[n - 1];
    z[n + iy] = r[n - 2];
    z[2 * n + iy] = r[extra[iy]];
  }
  fill_standard_normal(rng, noise_.data(), size_t(n));
  // new = A z + r0^(-5/6) B r
  VecMap y(innovation_.data(), n);
  y.noalias() = model_->template B_as<Real>().template triangularView<Eigen::Lower>() * VecMap(noise_.data(), n);
  y *= Real(noise_scale_);
  y.noalias() += model_->template A_as<Real>() * VecMap(stencil_.data(), 3 * n);
  // It replaces logical column 0 (both copies in the doubled row); the head then moves on, which
  // makes it logical column n-1.
  for (int iy = 0; iy < n; ++iy) {
    Real* r = ring_.data() + size_t(iy) * 2 * n;
    r[head_] = r[head_ + n] = y[iy];
  }
  head_ = head_ + 1 == n ? 0 : head_ + 1;
  coeffs_valid_ = false;
}

template <class Real>
void InfiniteScreen<Real>::advance(double dx, Rng& rng) {
  if (!(dx >= 0) || !std::isfinite(dx))
    throw InputError("InfiniteScreen::advance: dx must be finite and >= 0 (wind along +x only), got " + std::to_string(dx));
  if (dx == 0) return;
  // Position = extruded_ + shift_px_ pixels. The reference extrudes round(position) columns in all
  // (numpy: half to even); tracking the bounded remainder instead of the position in metres keeps
  // whole-pixel moves exact and the precision independent of the distance travelled.
  const double r = shift_px_ + dx / model_->grid().delta;
  int64_t k = int64_t(std::floor(r));
  const double frac = r - double(k);
  if (frac > 0.5 || (frac == 0.5 && ((extruded_ + k) & 1) != 0)) ++k;  // tie: even absolute count
  for (int64_t i = 0; i < k; ++i) {
    extrude_one(rng);
    ++extruded_;
  }
  shift_px_ = r - double(k);
  dirty_ = true;
}

template <class Real>
void InfiniteScreen<Real>::set_time(double t, double velocity, Rng& rng) {
  if (!std::isfinite(t) || t < t_)
    throw InputError("InfiniteScreen::set_time: time must not go backwards (now " + std::to_string(t_) + ", asked " +
                     std::to_string(t) + ")");
  if (!(velocity >= 0) || !std::isfinite(velocity))
    throw InputError("InfiniteScreen::set_time: velocity must be finite and >= 0 (wind along +x), got " +
                     std::to_string(velocity));
  advance(velocity * (t - t_), rng);
  t_ = t;
}

template <class Real>
void InfiniteScreen<Real>::set_interpolation(ShiftInterpolation interpolation) {
  if (interpolation != interpolation_) dirty_ = true;
  interpolation_ = interpolation;
}

template <class Real>
const Real* InfiniteScreen<Real>::phase() {
  if (dirty_) {
    compute_phase(out_.data());
    dirty_ = false;
  }
  return out_.data();
}

template <class Real>
void InfiniteScreen<Real>::stored_screen(Real* out) const {
  for (int iy = 0; iy < n_; ++iy) std::memcpy(out + size_t(iy) * n_, row(iy), sizeof(Real) * n_);
}

template <class Real>
void InfiniteScreen<Real>::update_spline_coefficients() {
  if (coeffs_valid_) return;
  const int n = n_;
  const int m = n + 2 * kSplinePad;
  // Transpose the screen into columns kSplinePad .. kSplinePad+n-1 (column-major), replicate the
  // edge columns into the pads (scipy's np.pad mode 'edge'), then filter along x.
  Real* c = coeffs_.data();
  for (int iy = 0; iy < n; ++iy) pointers_[iy] = row(iy);
  transpose_columns(pointers_.data(), n, c + size_t(kSplinePad) * n);
  for (int k = 0; k < kSplinePad; ++k) {
    std::memcpy(c + size_t(k) * n, c + size_t(kSplinePad) * n, sizeof(Real) * n);
    std::memcpy(c + size_t(kSplinePad + n + k) * n, c + size_t(kSplinePad + n - 1) * n, sizeof(Real) * n);
  }
  spline5_prefilter(c, m, n);
  coeffs_valid_ = true;
}

template <class Real>
void InfiniteScreen<Real>::compute_phase(Real* out) {
  const int n = n_;
  const double f = shift_px_;
  if (f == 0.0) {  // exact copy of the stored screen
    stored_screen(out);
    return;
  }
  const int fl = int(std::floor(f));  // -1 or 0
  const double x = f - fl;            // in [0, 1)
  double wd[6];
  switch (interpolation_) {
    case ShiftInterpolation::linear: {
      wd[0] = 1.0 - x;
      wd[1] = x;
      const Real w[2] = {Real(wd[0]), Real(wd[1])};
      for (int iy = 0; iy < n; ++iy) interpolate_row<Real, 2>(row(iy), n, fl, w, out + size_t(iy) * n);
      return;
    }
    case ShiftInterpolation::cubic: {
      cubic_weights(x, wd);
      const Real w[4] = {Real(wd[0]), Real(wd[1]), Real(wd[2]), Real(wd[3])};
      for (int iy = 0; iy < n; ++iy) interpolate_row<Real, 4>(row(iy), n, fl - 1, w, out + size_t(iy) * n);
      return;
    }
    case ShiftInterpolation::spline5: {
      update_spline_coefficients();
      spline5_weights(x, wd);
      // The prefilter's gain is folded into the weights (the filter is linear).
      double gain = 1.0;
      for (const double z : kSplinePoles) gain *= (1.0 - z) * (1.0 - 1.0 / z);
      Real w[6];
      for (int t = 0; t < 6; ++t) w[t] = Real(wd[t] * gain);
      // Output column j samples the padded coordinate j + kSplinePad + f: six knots from
      // j + kSplinePad + fl - 2.
      for (int i = 0; i < n + 5; ++i) pointers_[i] = coeffs_.data() + size_t(i + kSplinePad + fl - 2) * n;
      columns_to_rows(pointers_.data(), w, 6, n, out);
      return;
    }
  }
}

template class InfiniteScreen<float>;
template class InfiniteScreen<double>;

}  // namespace sapps
