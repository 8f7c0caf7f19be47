#pragma once
// A modal deformable mirror: surface = Σ_j a_j · mode_j (metres), modes given as full-grid maps.
// Reflection doubles the optical path: phase = 2 · (2π/λ) · surface.
// Surface statistics over the full grid (the reference's std and mean) come from a precomputed
// Gram matrix and mean vector, with no per-step reduction over pixels.
#include <string>
#include <vector>

#include "optics/grid.hpp"

namespace sapps {

struct ModalDmBasis {
  std::vector<std::vector<double>> modes;        // full-grid maps (unit actuator -> surface in metres per unit)
  std::vector<std::vector<double>> polynomials;  // optional: each mode as a polynomial in (x/R, y/R), same scale
  int polynomial_degree = 0;
  double polynomial_radius = 1;
  std::vector<std::string> names;
};

enum class ModeNormalisation { none, peak_to_peak_full_grid, rms_in_aperture };

// Zernike modes Noll first..first+count-1 on a disk of diameter D, normalised as asked.
ModalDmBasis zernike_dm_basis(const Grid& grid, const std::vector<double>& aperture, double diameter, int count,
                              int first, ModeNormalisation normalisation);

class ModalDm {
 public:
  explicit ModalDm(ModalDmBasis basis);
  int num_modes() const { return int(basis_.modes.size()); }
  const ModalDmBasis& basis() const { return basis_; }
  bool has_polynomial() const { return !basis_.polynomials.empty(); }
  // Population std of the surface over the full grid (zeros outside the aperture included).
  double surface_std_full_grid(const double* actuators) const;
  // Full surface map, metres.
  void surface(const double* actuators, double* out) const;
  // Surface as polynomial coefficients scaled by `scale` (e.g. 2/λ for turns of reflected phase).
  void surface_polynomial(const double* actuators, double scale, double* out) const;
  // Gram matrix over the full grid, (1/N) Σ_p m_j(p) m_k(p), and mean (1/N) Σ_p m_j(p).
  const std::vector<double>& gram() const { return gram_; }
  const std::vector<double>& mean() const { return mean_; }

 private:
  ModalDmBasis basis_;
  std::vector<double> gram_, mean_;
};

}  // namespace sapps
