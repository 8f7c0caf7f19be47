// Interaction matrix of the thesis' Zernike DM and Tikhonov reconstruction; tikhonov_inverse on
// a hand-computed SVD.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/error.hpp"
#include "optics/aperture.hpp"
#include "optics/shack_hartmann.hpp"
#include "optics/tikhonov.hpp"
#include "optics/zernike.hpp"

namespace sapps {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Noll 1..10 on the grid, each divided by its peak-to-peak over the full grid (A§5.1).
std::vector<std::vector<double>> ptp_zernikes(const Grid& g) {
  auto modes = zernike_basis(g, 10, 0.5);
  for (auto& m : modes) {
    const auto [lo, hi] = std::minmax_element(m.begin(), m.end());
    const double ptp = *hi - *lo;
    for (double& v : m) v /= ptp;
  }
  return modes;
}

TEST(Tikhonov, MatchesHandComputedSvd) {
  // M = U·diag(2, 0.5)·Vᵀ with U's columns (0.6, 0.8, 0), (0, 0, 1) and V a rotation by
  // (cos, sin) = (0.8, 0.6). With rcond = 0.1 the regularisation is (0.1·2)² = 0.04, so the
  // gains are 2/4.04 and 0.5/0.29.
  Eigen::MatrixXd U(3, 2), V(2, 2);
  U << 0.6, 0, 0.8, 0, 0, 1;
  V << 0.8, -0.6, 0.6, 0.8;
  const Eigen::Vector2d sigma(2.0, 0.5);
  const Eigen::MatrixXd M = U * sigma.asDiagonal() * V.transpose();
  const Eigen::Vector2d gain(2.0 / 4.04, 0.5 / 0.29);
  const Eigen::MatrixXd want = V * gain.asDiagonal() * U.transpose();
  const Eigen::MatrixXd got = tikhonov_inverse(M, 0.1);
  ASSERT_EQ(got.rows(), 2);
  ASSERT_EQ(got.cols(), 3);
  EXPECT_LT((got - want).cwiseAbs().maxCoeff(), 1e-14);
  // Entry (0, 0) by hand: V row 0 · gain · U row 0 = 0.8·(2/4.04)·0.6 + (−0.6)·(0.5/0.29)·0.
  EXPECT_NEAR(got(0, 0), 0.8 * (2.0 / 4.04) * 0.6, 1e-14);
  // rcond = 0: the pseudo-inverse, a left inverse of a full-column-rank matrix.
  EXPECT_LT((tikhonov_inverse(M, 0.0) * M - Eigen::Matrix2d::Identity()).cwiseAbs().maxCoeff(), 1e-14);
  // Default rcond 1e-3: R·M = diag(σ²/(σ² + (2e-3)²)), so the small σ = 0.5 loses 1.6e-5.
  const Eigen::MatrixXd rm = tikhonov_inverse(M) * M;
  EXPECT_NEAR((V.transpose() * rm * V)(1, 1), 0.25 / (0.25 + 4e-6), 1e-14);
  EXPECT_NEAR((V.transpose() * rm * V)(0, 0), 4.0 / (4.0 + 4e-6), 1e-14);
  // A zero singular value gets zero gain (rank-deficient input).
  Eigen::MatrixXd R(2, 2);
  R << 1, 1, 1, 1;
  const Eigen::MatrixXd Rp = tikhonov_inverse(R, 0.0);
  EXPECT_LT((Rp - Eigen::MatrixXd::Constant(2, 2, 0.25)).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_THROW(tikhonov_inverse(Eigen::MatrixXd(), 1e-3), InputError);
  EXPECT_THROW(tikhonov_inverse(M, -1.0), InputError);
}

TEST(ShackHartmannCalibration, InteractionMatrixReconstructsZernikes) {
  const Grid g = Grid::symmetric(240, 0.5);
  const auto aperture = circular_aperture(g, 0.5);
  const ShackHartmannSensor sh(g, aperture);
  const auto modes = ptp_zernikes(g);
  const Eigen::MatrixXd im_ref = interaction_matrix(sh, modes, CalibrationConvention::reference);
  const Eigen::MatrixXd im_cor = interaction_matrix(sh, modes, CalibrationConvention::corrected);
  ASSERT_EQ(im_ref.rows(), 218);
  ASSERT_EQ(im_ref.cols(), 10);
  EXPECT_TRUE(im_ref == 2.0 * im_cor);  // the reference's factor 2, exactly
  // Piston changes no intensity: its column is numerically zero against the others.
  EXPECT_LT(im_cor.col(0).norm(), 1e-9 * im_cor.col(1).norm());
  // Tip moves the x slopes, tilt the y slopes (x slopes come first).
  EXPECT_GT(im_cor.col(1).head(109).norm(), 100 * im_cor.col(1).tail(109).norm());
  EXPECT_GT(im_cor.col(2).tail(109).norm(), 100 * im_cor.col(2).head(109).norm());

  // A small random surface of modes 2..10 (a few nm), measured and reconstructed.
  Rng rng(5);
  Eigen::VectorXd truth = Eigen::VectorXd::Zero(10);
  for (int j = 1; j < 10; ++j) truth(j) = rng.uniform(-5e-9, 5e-9);
  const double k2 = 2 * 2 * kPi / sh.params().wavelength;
  std::vector<double> phase(g.size(), 0.0), slopes(sh.num_slopes());
  for (int j = 0; j < 10; ++j)
    for (int i = 0; i < g.size(); ++i) phase[i] += k2 * truth(j) * modes[j][i];
  sh.measure(phase.data(), nullptr, slopes.data(), 1e-4);
  const Eigen::Map<const Eigen::VectorXd> s(slopes.data(), sh.num_slopes());
  const Eigen::VectorXd a_cor = tikhonov_inverse(im_cor, 1e-3) * s;
  const Eigen::VectorXd a_ref = tikhonov_inverse(im_ref, 1e-3) * s;
  const double scale = truth.cwiseAbs().maxCoeff();
  for (int j = 1; j < 10; ++j) EXPECT_NEAR(a_cor(j), truth(j), 0.01 * scale) << "mode " << j + 1;
  EXPECT_LT(std::abs(a_cor(0)), 1e-3 * scale);  // piston: no gain
  for (int j = 0; j < 10; ++j) EXPECT_NEAR(a_ref(j), 0.5 * a_cor(j), 1e-12 * scale) << "mode " << j + 1;

  // The probe size defaults to 0.01 λ, and a wrong-sized mode is refused.
  EXPECT_TRUE(interaction_matrix(sh, modes, 0.01 * 1.5e-6, CalibrationConvention::reference) == im_ref);
  EXPECT_THROW(interaction_matrix(sh, {std::vector<double>(7, 0.0)}, CalibrationConvention::reference), InputError);
  EXPECT_THROW(interaction_matrix(sh, modes, -1.0, CalibrationConvention::reference), InputError);
}

}  // namespace
}  // namespace sapps
