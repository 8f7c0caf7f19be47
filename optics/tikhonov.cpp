#include "optics/tikhonov.hpp"

#include <cmath>
#include <string>

#include "core/error.hpp"

namespace sapps {

Eigen::MatrixXd tikhonov_inverse(const Eigen::MatrixXd& M, double rcond) {
  if (M.size() == 0) throw InputError("tikhonov_inverse: empty matrix");
  if (!(rcond >= 0) || !std::isfinite(rcond))
    throw InputError("tikhonov_inverse: rcond must be finite and >= 0, got " + std::to_string(rcond));
  if (!M.allFinite()) throw InputError("tikhonov_inverse: matrix has non-finite entries");

  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(M, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd& s = svd.singularValues();  // sorted, s(0) = σ_max
  const double eps2 = (rcond * s(0)) * (rcond * s(0));
  Eigen::VectorXd gain(s.size());
  for (Eigen::Index k = 0; k < s.size(); ++k) {
    const double d = s(k) * s(k) + eps2;
    gain(k) = d > 0 ? s(k) / d : 0.0;  // an exactly zero σ (with rcond = 0) gets gain 0
  }
  return svd.matrixV() * gain.asDiagonal() * svd.matrixU().transpose();
}

}  // namespace sapps
