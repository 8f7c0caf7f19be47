#include "optics/infinite_screen.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <new>
#include <string>
#include <type_traits>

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
  pack_panels();
}

namespace {
template <class Real>
void pack_panels_as(const InfiniteScreenModel::View<Real>& A, const InfiniteScreenModel::View<Real>& B, int n,
                    const std::vector<size_t>& offset, char* base) {
  constexpr int R = InfiniteScreenModel::panel_rows<Real>();
  for (size_t p = 0; p < offset.size(); ++p) {
    Real* dst = reinterpret_cast<Real*>(base + offset[p]);
    const int i0 = int(p) * R, bcols = std::min(n, i0 + R);
    auto column = [&](auto value) {
      for (int r = 0; r < R; ++r) dst[r] = i0 + r < n ? value(i0 + r) : Real(0);
      dst += R;
    };
    for (int c = 0; c < bcols; ++c) column([&](int row) { return B(row, c); });
    for (int block : {2, 1, 0})
      for (int c = 0; c < n; ++c) column([&](int row) { return A(row, block * n + c); });
  }
}
}  // namespace

void InfiniteScreenModel::pack_panels() {
  char* base = storage_.as<char>();
  pack_panels_as<double>(A_d_, B_d_, grid_.n, panel_offset_d_, base);
  pack_panels_as<float>(A_f_, B_f_, grid_.n, panel_offset_f_, base);
}

template <>
const double* InfiniteScreenModel::panel<double>(int p) const {
  return reinterpret_cast<const double*>(storage_.as<char>() + panel_offset_d_[p]);
}
template <>
const float* InfiniteScreenModel::panel<float>(int p) const {
  return reinterpret_cast<const float*>(storage_.as<char>() + panel_offset_f_[p]);
}

namespace {
size_t round_up64(size_t bytes) { return (bytes + 63) / 64 * 64; }
}  // namespace

void InfiniteScreenModel::bind_views(bool allocate) {
  const int n = grid_.n, nz = 3 * n;
  const size_t a_d = round_up64(sizeof(double) * size_t(n) * nz), b_d = round_up64(sizeof(double) * size_t(n) * n);
  const size_t a_f = round_up64(sizeof(float) * size_t(n) * nz), b_f = round_up64(sizeof(float) * size_t(n) * n);
  // The panels follow the four matrices.
  size_t total = a_d + b_d + a_f + b_f;
  auto lay_out = [&](std::vector<size_t>& offset, int R, size_t bytes) {
    offset.clear();
    for (int i0 = 0; i0 < n; i0 += R) {
      offset.push_back(total);
      total += round_up64(bytes * R * size_t(std::min(n, i0 + R) + 3 * n));
    }
  };
  lay_out(panel_offset_d_, panel_rows<double>(), sizeof(double));
  lay_out(panel_offset_f_, panel_rows<float>(), sizeof(float));
  if (allocate && storage_.bytes() != total) storage_ = LargeBuffer(total);
  if (storage_.bytes() != total) {  // moved from a moved-from model: empty views
    new (&A_d_) View<double>(nullptr, 0, 0);
    new (&B_d_) View<double>(nullptr, 0, 0);
    new (&A_f_) View<float>(nullptr, 0, 0);
    new (&B_f_) View<float>(nullptr, 0, 0);
    panel_offset_d_.clear();
    panel_offset_f_.clear();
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
// Kernels
// =============================================================================================
namespace {

#if defined(__AVX__) && defined(__FMA__)
template <class Real>
struct Simd;
template <>
struct Simd<float> {
  using V = __m256;
  static constexpr int kWidth = 8;
  static V load(const float* p) { return _mm256_load_ps(p); }
  static V loadu(const float* p) { return _mm256_loadu_ps(p); }
  static void store(float* p, V v) { _mm256_store_ps(p, v); }
  static void storeu(float* p, V v) { _mm256_storeu_ps(p, v); }
  static V sub(V a, V b) { return _mm256_sub_ps(a, b); }
  static V broadcast(const float* p) { return _mm256_broadcast_ss(p); }
  static V set1(float x) { return _mm256_set1_ps(x); }
  static V mul(V a, V b) { return _mm256_mul_ps(a, b); }
  static V fma(V a, V b, V c) { return _mm256_fmadd_ps(a, b, c); }
};
template <>
struct Simd<double> {
  using V = __m256d;
  static constexpr int kWidth = 4;
  static V load(const double* p) { return _mm256_load_pd(p); }
  static V loadu(const double* p) { return _mm256_loadu_pd(p); }
  static void store(double* p, V v) { _mm256_store_pd(p, v); }
  static void storeu(double* p, V v) { _mm256_storeu_pd(p, v); }
  static V sub(V a, V b) { return _mm256_sub_pd(a, b); }
  static V broadcast(const double* p) { return _mm256_broadcast_sd(p); }
  static V set1(double x) { return _mm256_set1_pd(x); }
  static V mul(V a, V b) { return _mm256_mul_pd(a, b); }
  static V fma(V a, V b, V c) { return _mm256_fmadd_pd(a, b, c); }
};
#endif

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

}  // namespace

// =============================================================================================
// State
// =============================================================================================

// Distance (columns) over which a change of the prefilter's input, or an approximate boundary of
// a window, has decayed below the rounding of Real: |z1|^K, z1 = -0.4306, is 9e-9 for K = 22 and
// 8e-17 for K = 44.
template <class Real>
constexpr int kSplineReach = sizeof(Real) == 4 ? 22 : 44;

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
  const int n = n_;
  constexpr int R = InfiniteScreenModel::panel_rows<Real>();
  panels_ = (n + R - 1) / R;
  // One buffer for the state, each array at a 64-byte boundary.
  size_t total = 0;
  auto place = [&](size_t count) {
    const size_t at = total;
    total += (count * sizeof(Real) + 63) / 64 * 64;
    return at / sizeof(Real);
  };
  const size_t nn = size_t(n) * n;
  screen_at_ = place(nn);
  out_at_ = place(nn);
  gather_at_ = place(3 * size_t(n));
  noise_at_ = place(3 * size_t(n));
  acc_at_ = place(3 * size_t(panels_) * R);
  state_ = LargeBuffer(total);
  std::memset(buf(screen_at_), 0, sizeof(Real) * nn);  // a flat screen
  std::memset(buf(out_at_), 0, sizeof(Real) * nn);
  pointers_.assign(n + 2 * kSplinePad + 64, nullptr);
  stage_pointers_.assign(4 * size_t(n + 2 * kSplinePad), nullptr);
  dirty_ = false;  // flat screen, flat output
}

template <class Real>
InfiniteScreen<Real>::InfiniteScreen(const InfiniteScreenModel& model, const StaticScreenGenerator& generator, double r0,
                                     const double* initial_screen, ShiftInterpolation interpolation)
    : InfiniteScreen(model, generator, r0, interpolation) {
  set_screen(initial_screen);
}

template <class Real>
void InfiniteScreen<Real>::load_rows(const Real* rows) {
  // Row-major n×n into the column ring (logical column L in slot L).
  const int n = n_;
  for (int i = 0; i < n; ++i) pointers_[i] = rows + size_t(i) * n;
  const Real one = 1;
  columns_to_rows<Real, 1>(pointers_.data(), &one, n, buf(screen_at_));  // rows are the columns of the transpose
  head_ = 0;
  t_ = shift_px_ = 0;
  extruded_ = 0;
  dirty_ = false;
  coef_valid_ = false;
}

template <class Real>
void InfiniteScreen<Real>::reset(Rng& rng) {
  // Generate straight into the output buffer: it is also the unshifted phase.
  generator_->generate(rng, r0_, buf(out_at_));
  load_rows(buf(out_at_));
}

template <class Real>
void InfiniteScreen<Real>::set_screen(const double* phase) {
  if (!phase) throw InputError("InfiniteScreen::set_screen: null screen");
  Real* out = buf(out_at_);
  for (size_t i = 0; i < size_t(n_) * n_; ++i) out[i] = Real(phase[i]);
  load_rows(out);
}

template <class Real>
void InfiniteScreen<Real>::extrude(int k, Rng& rng) {
  // k (<= 3) new columns y_0 .. y_{k-1} at once. Column j's stencil is [u_j; v_j; e_j]: u_j (the
  // column n-1 after j extrusions) = c1, y_0, y_1; v_j (column n-2) = c2, c1, y_0; e_j (the extra
  // pixels) = column n-1-d_iy+j of the current screen for row iy (d >= 2 keeps them there for
  // j <= 2). Every column sums s·B r_j, then A3 e_j, A2 v_j, A1 u_j, each in column order (one
  // rounding whatever k); A2 and A1 reach the not yet known y_j in later passes, so A3 and B are
  // read once for all k columns, and A2, A1 once per column that needs them.
  const int n = n_;
  constexpr int R = InfiniteScreenModel::panel_rows<Real>();
  const size_t pn = size_t(panels_) * R;
  const int* extra = model_->extra_column().data();
  Real* e = buf(gather_at_);
  Real* r = buf(noise_at_);
  Real* acc = buf(acc_at_);
  for (int j = 0; j < k; ++j) {
    for (int iy = 0; iy < n; ++iy) e[size_t(j) * n + iy] = column(extra[iy] + j)[iy];
    fill_standard_normal(rng, r + size_t(j) * n, size_t(n));
    for (int iy = 0; iy < n; ++iy) r[size_t(j) * n + iy] *= Real(noise_scale_);
  }
  std::memset(acc, 0, sizeof(Real) * pn * k);
  const Real* c1 = column(n - 1);
  const Real* c2 = column(n - 2);
  Real* y[3] = {acc, acc + pn, acc + 2 * pn};
  const Real* rs[3] = {r, r + n, r + 2 * n};
  const Real* es[3] = {e, e + n, e + 2 * n};
  auto a_block = [&](int p, int block) {  // 0: A3 (extra pixels), 1: A2, 2: A1
    const int bcols = std::min(n, p * R + R);
    return model_->template panel<Real>(p) + size_t(bcols + block * n) * R;
  };
  if (k == 1) {
    // One vector per block: B panel by panel, then A3 and A2 three panels at a time (enough
    // independent chains to hide the FMA latency).
    for (int p = 0; p < panels_; ++p) {
      Real* const a[1] = {y[0] + size_t(p) * R};
      panel_fma_q<Real>(model_->template panel<Real>(p), std::min(n, p * R + R), 1, rs, a);
    }
    all_panels_fma<Real>(panels_, n, [&](int p) { return a_block(p, 0); }, es[0], y[0]);
    all_panels_fma<Real>(panels_, n, [&](int p) { return a_block(p, 1); }, c2, y[0]);
  } else {
    // 2-3 vectors per block: panel by panel, its B, A3 and A2 read as one stream.
    for (int p = 0; p < panels_; ++p) {
      const int bcols = std::min(n, p * R + R);
      Real* const a[3] = {y[0] + size_t(p) * R, y[1] + size_t(p) * R, y[2] + size_t(p) * R};
      panel_fma_q<Real>(model_->template panel<Real>(p), bcols, k, rs, a);
      panel_fma_q<Real>(a_block(p, 0), n, k, es, a);
      const Real* v[2] = {c2, c1};
      panel_fma_q<Real>(a_block(p, 1), n, 2, v, a);
    }
  }
  all_panels_fma<Real>(panels_, n, [&](int p) { return a_block(p, 2); }, c1, y[0]);
  // Later sweeps alternate direction: each starts on the panels the previous one read last.
  if (k >= 2) {
    all_panels_fma<Real>(panels_, n, [&](int p) { return a_block(p, 2); }, y[0], y[1], true);
    if (k == 3) all_panels_fma<Real>(panels_, n, [&](int p) { return a_block(p, 1); }, y[0], y[2]);
  }
  if (k == 3) all_panels_fma<Real>(panels_, n, [&](int p) { return a_block(p, 2); }, y[1], y[2], true);
  // The new columns replace logical columns 0 .. k-1, which then become n-k .. n-1.
  for (int j = 0; j < k; ++j) std::memcpy(slot((head_ + j) % n), y[j], sizeof(Real) * n);
  head_ = (head_ + k) % n;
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
  // Groups of up to 3 (the extra pixels stay inside the stored screen; for n < 6 fewer, so that
  // the new columns never overwrite columns n-2, n-1 of the stencil).
  const int64_t group = std::max(1, std::min(3, n_ - 3));
  for (int64_t done = 0; done < k;) {
    const int g = int(std::min(group, k - done));
    extrude(g, rng);
    done += g;
    extruded_ += g;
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
    compute_phase(buf(out_at_));
    dirty_ = false;
  }
  return buf(out_at_);
}

template <class Real>
void InfiniteScreen<Real>::stored_screen(Real* out) const {
  std::vector<const Real*> cols(n_);
  for (int i = 0; i < n_; ++i) cols[i] = column(i);
  const Real one = 1;
  columns_to_rows<Real, 1>(cols.data(), &one, n_, out);
}

template <class Real>
void InfiniteScreen<Real>::copy_stored_screen(Real* out) {
  for (int i = 0; i < n_; ++i) pointers_[i] = column(i);  // as stored_screen, without allocating
  const Real one = 1;
  columns_to_rows<Real, 1>(pointers_.data(), &one, n_, out);
}

namespace {
// Per-thread scratch for a window's causal passes (u1, then u2 over the same columns).
template <class Real>
Real* filter_scratch(size_t count) {
  thread_local LargeBuffer buffer;
  if (buffer.bytes() < count * sizeof(Real)) buffer = LargeBuffer(count * sizeof(Real));
  return buffer.as<Real>();
}
}  // namespace

template <class Real>
void InfiniteScreen<Real>::filter_window(int a, int w) {
  // Logical coefficient columns [a, a + w). Input of column L: screen column clamp(L - pad)
  // (scipy's 'edge' padding). The coefficients c and the first pole's anti-causal pass v1 go to
  // their rings; the causal passes u1, u2 to scratch, except at the column the next right window
  // continues from (saved_column_), which is kept.
  const int n = n_, m = n + 2 * kSplinePad;
  const bool starts = a == 0, ends = a + w == m;
  const int inputs = starts ? std::max(w, std::min(m, 56)) : w;  // the mirror initialisation reads ahead
  const Real** in = pointers_.data();
  for (int i = 0; i < inputs; ++i) in[i] = column(std::clamp(a + i - kSplinePad, 0, n - 1));
  Real* scratch = filter_scratch<Real>(size_t(w) * n);
  Real** c = stage_pointers_.data();
  Real** u1 = c + m;
  Real** v1 = u1 + m;
  Real** u2 = v1 + m;
  const int keep = saved_column();
  for (int i = 0; i < w; ++i) {
    const int sl = (coef_head_ + a + i) % m;
    c[i] = ring(0, sl), v1[i] = ring(1, sl);
    u1[i] = a + i == keep ? saved(0) : scratch + size_t(i) * n;
    u2[i] = a + i == keep ? saved(1) : scratch + size_t(i) * n;
  }
  FilterWindow<Real> f{w, m, n, starts && ends, in, u1, v1, u2, c};
  if (!starts) {  // the previous update kept u1, u2 at this window's column a - 1
    f.left_u1 = saved(0);
    f.left_u2 = saved(1);
  }
  if (!ends) {
    const int sl = (coef_head_ + a + w) % m;
    f.right_v1 = ring(1, sl);
    f.right_c = ring(0, sl);
  }
  spline5_filter(f);
}

template <class Real>
int InfiniteScreen<Real>::saved_column() const {
  return n_ + kSplinePad - 1 - kSplineReach<Real>;  // m - pad - 1 - K
}

template <class Real>
void InfiniteScreen<Real>::update_spline_coefficients() {
  // The coefficients of logical column L (padded row position L) live in ring slot
  // (coef_head_ + L) mod m, with the first pole's anti-causal pass v1. After k more extrusions the
  // old columns moved by k: only the first pad + K and the last pad + k + K columns differ by
  // more than the rounding (K = kSplineReach: a change of the input decays as 0.43^distance
  // through every pass), and those two windows are refiltered, each continuing the filter's
  // passes from its inner end: the right one from the causal passes u1, u2 kept at logical column
  // m - pad - 1 - K (which is its column a - 1 now), the left one from the rings' v1 and c.
  // Otherwise (a new screen, or many columns) the whole row is filtered: exactly scipy's
  // algorithm.
  const int n = n_, m = n + 2 * kSplinePad;
  constexpr int K = kSplineReach<Real>;
  const int64_t k = extruded_ - coef_extruded_;
  if (coef_valid_ && k == 0) return;
  if (spline_.bytes() == 0) {  // allocated on first use: the other interpolations never need it
    spline_ = LargeBuffer(sizeof(Real) * (2 * size_t(m) * n + 2 * size_t(n)));
    coef_valid_ = false;
  }
  const int64_t keep_right = kSplinePad + k + K, keep_left = kSplinePad + K;
  if (!coef_valid_ || keep_left + keep_right >= m) {
    coef_head_ = 0;
    filter_window(0, m);
  } else {
    coef_head_ = int((coef_head_ + k) % m);
    filter_window(int(m - keep_right), int(keep_right));
    filter_window(0, int(keep_left));
  }
  coef_valid_ = true;
  coef_extruded_ = extruded_;
}

template <class Real>
void InfiniteScreen<Real>::compute_phase(Real* out) {
  const int n = n_;
  const double f = shift_px_;
  if (f == 0.0) {  // exact copy of the stored screen
    copy_stored_screen(out);
    return;
  }
  const int fl = int(std::floor(f));  // -1 or 0
  const double x = f - fl;            // in [0, 1)
  double wd[6];
  // Column pointers for output column j's first tap at screen column j + off, clamped ('nearest').
  auto clamped = [&](int off, int taps) {
    for (int i = 0; i < n + taps - 1; ++i) pointers_[i] = column(std::clamp(i + off, 0, n - 1));
  };
  switch (interpolation_) {
    case ShiftInterpolation::linear: {
      const Real w[2] = {Real(1.0 - x), Real(x)};
      clamped(fl, 2);
      columns_to_rows<Real, 2>(pointers_.data(), w, n, out);
      return;
    }
    case ShiftInterpolation::cubic: {
      cubic_weights(x, wd);
      const Real w[4] = {Real(wd[0]), Real(wd[1]), Real(wd[2]), Real(wd[3])};
      clamped(fl - 1, 4);
      columns_to_rows<Real, 4>(pointers_.data(), w, n, out);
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
      // Output column j samples the padded coordinate j + pad + f: six knots from j + pad + fl - 2.
      const int m = n + 2 * kSplinePad;
      for (int i = 0; i < n + 5; ++i) pointers_[i] = coefficient_slot((coef_head_ + i + kSplinePad + fl - 2) % m);
      columns_to_rows<Real, 6>(pointers_.data(), w, n, out);
      return;
    }
  }
}

template class InfiniteScreen<float>;
template class InfiniteScreen<double>;

}  // namespace sapps
