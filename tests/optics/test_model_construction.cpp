// InfiniteScreenModel construction: the fast path (tabulated covariances, one partial Cholesky of
// the joint covariance, tiled triangular solve) against the direct construction it replaced
// (dense C_zz, C_xz, C_xx from VonKarman::covariance, Eigen LLT, A = C_xz C_zz⁻¹ by solve,
// Σ = C_xx - A C_zx, B from the eigen-decomposition and QR of Σ). Copy and move of the model.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include <Eigen/Dense>

#include "core/rng.hpp"
#include "optics/infinite_screen.hpp"
#include "optics/von_karman.hpp"

namespace sapps {
namespace {

constexpr double kL0 = 10.0;
constexpr double kEps = 1.1102230246251565e-16;  // unit roundoff of double

struct Direct {
  Eigen::MatrixXd Czz, Cxz, A, B;
  double min_eig = 0;
};

// The previous construction, written out plainly, on the model's own stencil.
Direct direct_construction(const Grid& grid, const std::vector<int>& extra) {
  const int n = grid.n, nz = 3 * n;
  const VonKarman unit(1.0, kL0);
  std::vector<int> zx(nz), zy(nz);
  for (int iy = 0; iy < n; ++iy) {
    zx[iy] = n - 1, zy[iy] = iy;
    zx[n + iy] = n - 2, zy[n + iy] = iy;
    zx[2 * n + iy] = extra[iy], zy[2 * n + iy] = iy;
  }
  auto cov = [&](int x0, int y0, int x1, int y1) {
    const double dx = x0 - x1, dy = y0 - y1;
    return unit.covariance(grid.delta * std::sqrt(dx * dx + dy * dy));
  };
  Direct d;
  d.Czz.resize(nz, nz);
  d.Cxz.resize(n, nz);
  Eigen::MatrixXd Cxx(n, n);
  for (int q = 0; q < nz; ++q)
    for (int p = 0; p < nz; ++p) d.Czz(p, q) = cov(zx[p], zy[p], zx[q], zy[q]);
  for (int q = 0; q < nz; ++q)
    for (int i = 0; i < n; ++i) d.Cxz(i, q) = cov(n, i, zx[q], zy[q]);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) Cxx(i, j) = cov(n, i, n, j);
  Eigen::LLT<Eigen::MatrixXd> llt(d.Czz);
  d.A = llt.solve(d.Cxz.transpose()).transpose();
  Eigen::MatrixXd sigma = Cxx - d.A * d.Cxz.transpose();
  sigma = 0.5 * (sigma + sigma.transpose()).eval();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(sigma);
  d.min_eig = eig.eigenvalues().minCoeff();
  const Eigen::MatrixXd half =
      eig.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal() * eig.eigenvectors().transpose();
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(half);
  d.B = qr.matrixQR().triangularView<Eigen::Upper>().toDenseMatrix().transpose();
  return d;
}

void expect_same_operators(const Grid& grid, double extra_pixel_p, uint64_t seed) {
  SCOPED_TRACE("n = " + std::to_string(grid.n) + ", p = " + std::to_string(extra_pixel_p));
  const InfiniteScreenModel model(grid, kL0, seed, extra_pixel_p);
  const Direct d = direct_construction(grid, model.extra_column());
  const int n = grid.n;

  // A = C_xz C_zz⁻¹ is ill-conditioned (cond(C_zz) ≈ 2e8 at n = 240): two backward-stable
  // computations differ by up to ~cond·u relative, whatever the algorithm (the direct LLT and an
  // LDLT of the same matrix differ by 3e-10 at n = 240). So the elementwise bound is cond·u, and
  // the well-conditioned quantities are held much tighter:
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> zz(d.Czz, Eigen::EigenvaluesOnly);
  const double cond = zz.eigenvalues().maxCoeff() / zz.eigenvalues().minCoeff();
  const double scale_a = d.A.cwiseAbs().maxCoeff();
  EXPECT_LT((model.A() - d.A).cwiseAbs().maxCoeff(), cond * kEps * scale_a);
  // - both solve C_zz Aᵀ = C_zx to the same backward error;
  const double res_new = (model.A() * d.Czz - d.Cxz).norm() / d.Cxz.norm();
  const double res_old = (d.A * d.Czz - d.Cxz).norm() / d.Cxz.norm();
  EXPECT_LT(res_new, 1e-14);
  EXPECT_LT(res_new, 2 * res_old + 1e-16);
  // - the conditional mean A z of stencils drawn from the model's own law z ~ N(0, C_zz) (the
  //   differences of A lie along C_zz's small eigenvalues, which such z hardly excite) agrees to
  //   ~1e-12 of its size.
  const Eigen::MatrixXd L = Eigen::LLT<Eigen::MatrixXd>(d.Czz).matrixL();
  Rng rng(17);
  Eigen::MatrixXd w(3 * n, 16);
  for (Eigen::Index i = 0; i < w.size(); ++i) w.data()[i] = rng.normal();
  const Eigen::MatrixXd z = L * w;
  const Eigen::MatrixXd mean_old = d.A * z;
  EXPECT_LT((model.A() * z - mean_old).norm() / mean_old.norm(), 1e-10);

  // B: Σ = C_xx - A C_zx loses ~6 digits to cancellation (C(0) ≈ 0.2 m^(-5/3)·L0^(5/3) against
  // Σ ≈ 1e-4), so B is determined to ~C(0)/‖Σ‖·u ≈ 1e-10 relative; it must also keep the
  // reference's column signs (those of the QR), exactly.
  const double c0 = VonKarman(1.0, kL0).variance();
  const double scale_b = d.B.cwiseAbs().maxCoeff();
  const double sigma_norm = (d.B * d.B.transpose()).cwiseAbs().maxCoeff();
  EXPECT_LT((model.B() - d.B).cwiseAbs().maxCoeff(), 4 * n * c0 / sigma_norm * kEps * scale_b);
  for (int i = 0; i < n; ++i) EXPECT_EQ(model.B()(i, i) > 0, d.B(i, i) > 0) << "column " << i;
  EXPECT_EQ(model.B().triangularView<Eigen::StrictlyUpper>().toDenseMatrix().norm(), 0.0);
  EXPECT_NEAR(model.min_innovation_eigenvalue(), d.min_eig, 1e-6 * d.min_eig);

  // The float operators are the double ones rounded.
  EXPECT_EQ((model.A_as<float>() - model.A().cast<float>()).norm(), 0.0f);
  EXPECT_EQ((model.B_as<float>() - model.B().cast<float>()).norm(), 0.0f);
}

TEST(InfiniteScreenModelConstruction, MatchesTheDirectConstructionThesisGrid) {
  expect_same_operators(Grid::symmetric(240, 0.5), 0.5, 0);
}

TEST(InfiniteScreenModelConstruction, MatchesTheDirectConstructionFarStencilAndOddSizes) {
  // p = 0.05 reaches across the grid (all column offsets occur, up to |dx| = n); n not a multiple
  // of the block sizes.
  expect_same_operators(Grid::symmetric(48, 0.1), 0.05, 3);
  expect_same_operators(Grid::symmetric(101, 0.2), 0.05, 1);
  expect_same_operators(Grid::symmetric(7, 0.02), 0.5, 2);
}

TEST(InfiniteScreenModelConstruction, CopiesAndMovesOwnTheirOperators) {
  const Grid grid = Grid::symmetric(48, 0.1);
  auto original = std::make_unique<InfiniteScreenModel>(grid, kL0, 5);
  const Eigen::MatrixXd A = original->A(), B = original->B();
  const Eigen::MatrixXf Af = original->A_as<float>();
  InfiniteScreenModel copy(*original);
  InfiniteScreenModel assigned(grid, kL0, 6);
  assigned = *original;
  InfiniteScreenModel moved(std::move(*original));
  original.reset();  // the copies must not refer to its storage
  for (const InfiniteScreenModel* m : {&copy, &assigned, &moved}) {
    EXPECT_EQ(m->A(), A);
    EXPECT_EQ(m->B(), B);
    EXPECT_EQ(m->A_as<float>(), Af);
    EXPECT_EQ(m->extra_column(), copy.extra_column());
  }
  EXPECT_NE(copy.A().data(), moved.A().data());
  InfiniteScreenModel target(grid, kL0, 7);
  target = std::move(copy);
  EXPECT_EQ(target.A(), A);
  EXPECT_EQ(target.B_as<float>(), B.cast<float>());
}

}  // namespace
}  // namespace sapps
