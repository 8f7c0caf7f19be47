#include "optics/infinite_screen.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <new>
#include <string>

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

}  // namespace sapps
