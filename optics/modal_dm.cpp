#include "optics/modal_dm.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "optics/zernike.hpp"

namespace sapps {

ModalDmBasis zernike_dm_basis(const Grid& grid, const std::vector<double>& aperture, double diameter, int count,
                              int first, ModeNormalisation normalisation) {
  ModalDmBasis b;
  b.modes = zernike_basis(grid, count, diameter, first);
  int degree = 0;
  for (int k = 0; k < count; ++k) degree = std::max(degree, noll_to_nm(first + k).first);
  const bool polynomial_form = degree <= kZernikeMaxPolynomialOrder;
  b.polynomial_degree = polynomial_form ? degree : 0;
  b.polynomial_radius = 0.5 * diameter;
  for (int k = 0; k < count; ++k) {
    if (polynomial_form) b.polynomials.push_back(zernike_polynomial(first + k, degree));
    b.names.push_back("Z" + std::to_string(first + k));
    double scale = 1;
    auto& m = b.modes[k];
    if (normalisation == ModeNormalisation::peak_to_peak_full_grid) {
      const auto [lo, hi] = std::minmax_element(m.begin(), m.end());
      scale = 1.0 / (*hi - *lo);
    } else if (normalisation == ModeNormalisation::rms_in_aperture) {
      double s = 0;
      int cnt = 0;
      for (size_t i = 0; i < m.size(); ++i)
        if (aperture[i] != 0) {
          s += m[i] * m[i];
          ++cnt;
        }
      scale = 1.0 / std::sqrt(s / cnt);
    }
    for (double& v : m) v *= scale;
    if (polynomial_form)
      for (double& v : b.polynomials.back()) v *= scale;
  }
  return b;
}

namespace {
constexpr int kMaxLoopGramModes = 64;
}  // namespace

ModalDm::ModalDm(ModalDmBasis basis) : basis_(std::move(basis)) {
  const int nm = num_modes();
  if (nm == 0) throw InputError("modal DM: no modes");
  const size_t np = basis_.modes[0].size();
  gram_.assign(size_t(nm) * nm, 0);
  mean_.assign(nm, 0);
  if (nm > kMaxLoopGramModes) {
    // Hundreds of modes: one matrix product (~1 s for 1000 modes instead of minutes of dot products).
    Eigen::MatrixXd M(np, nm);
    for (int j = 0; j < nm; ++j) M.col(j) = Eigen::Map<const Eigen::VectorXd>(basis_.modes[j].data(), Eigen::Index(np));
    Eigen::MatrixXd G = Eigen::MatrixXd::Zero(nm, nm);
    G.selfadjointView<Eigen::Lower>().rankUpdate(M.transpose(), 1.0 / double(np));
    for (int j = 0; j < nm; ++j) {
      mean_[j] = M.col(j).sum() / double(np);
      for (int k = 0; k <= j; ++k) gram_[j * nm + k] = gram_[k * nm + j] = G(j, k);
    }
    return;
  }
  // The thesis's few modes: plain dot products, in the order the committed results were made with.
  for (int j = 0; j < nm; ++j) {
    double s = 0;
    for (size_t p = 0; p < np; ++p) s += basis_.modes[j][p];
    mean_[j] = s / double(np);
    for (int k = 0; k <= j; ++k) {
      double g = 0;
      for (size_t p = 0; p < np; ++p) g += basis_.modes[j][p] * basis_.modes[k][p];
      gram_[j * nm + k] = gram_[k * nm + j] = g / double(np);
    }
  }
}

double ModalDm::surface_std_full_grid(const double* a) const {
  const int nm = num_modes();
  double second = 0, first = 0;
  for (int j = 0; j < nm; ++j) {
    first += mean_[j] * a[j];
    for (int k = 0; k < nm; ++k) second += a[j] * gram_[j * nm + k] * a[k];
  }
  return std::sqrt(std::max(0.0, second - first * first));
}

void ModalDm::surface(const double* a, double* out) const {
  const size_t np = basis_.modes[0].size();
  std::fill(out, out + np, 0.0);
  for (int j = 0; j < num_modes(); ++j) {
    if (a[j] == 0) continue;
    const auto& m = basis_.modes[j];
    for (size_t p = 0; p < np; ++p) out[p] += a[j] * m[p];
  }
}

void ModalDm::surface_polynomial(const double* a, double scale, double* out) const {
  if (!has_polynomial()) throw InputError("modal DM: this basis has no polynomial form");
  const size_t nc = basis_.polynomials[0].size();
  std::fill(out, out + nc, 0.0);
  for (int j = 0; j < num_modes(); ++j)
    for (size_t c = 0; c < nc; ++c) out[c] += scale * a[j] * basis_.polynomials[j][c];
}

}  // namespace sapps
