#pragma once
// Tikhonov-regularised pseudo-inverse (HCIPy's inverse_tikhonov).
#include <Eigen/Dense>

namespace sapps {

// With the thin SVD M = U·diag(σ)·Vᵀ: returns V·diag(σ / (σ² + (rcond·σ_max)²))·Uᵀ, of shape
// cols × rows. rcond = 0 gives the Moore–Penrose pseudo-inverse (zero singular values map to 0).
// Throws InputError for an empty matrix, a negative or non-finite rcond, or non-finite entries.
Eigen::MatrixXd tikhonov_inverse(const Eigen::MatrixXd& M, double rcond = 1e-3);

}  // namespace sapps
