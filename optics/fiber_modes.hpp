#pragma once
// Guided modes of optical fibres, sampled on a focal-plane grid and normalised numerically
// (Σ |M|² δ² = 1), as real fields. Coupling into a fibre is Σ over modes of the overlap with the
// incident field; the code's propagation phase β_j·L is kept for the reference's exact Gram form.
#include <string>
#include <vector>

#include "optics/grid.hpp"

namespace sapps {

struct FiberMode {
  std::string name;         // e.g. "LP11"
  int l = 0;                // azimuthal order
  bool sine = false;        // true: sin(-l θ) copy, false: cos(l θ)
  double u = 0, w = 0;      // transverse core / cladding parameters (step-index only)
  double beta = 0;          // the reference's sqrt((V² + w² − u²) / (2 a²)); 0 for a Gaussian mode
  std::vector<double> field;  // n*n samples on the focal grid
};

struct LpRoot {
  int l;
  double u, w;
};

// Normalised frequency V = 2π/λ · a · NA.
double fiber_v_number(double core_radius, double numerical_aperture, double wavelength);
// Roots of the weakly guiding LP eigenvalue equation J_l(u)/(u J_{l+1}(u)) = K_l(w)/(w K_{l+1}(w)),
// found as HCIPy's make_lp_modes scans them (501 points of u = V cos θ) and refined to machine precision.
std::vector<LpRoot> lp_mode_roots(double v_number);
// All guided LP modes of a step-index fibre, sorted by the reference's β (descending); for l > 0 the
// sin(-lθ) copy precedes the cos(lθ) copy.
std::vector<FiberMode> step_index_fiber_modes(const Grid& focal, double core_radius, double numerical_aperture,
                                              double wavelength);
// The fundamental Gaussian mode exp(-r²/w²) of a true single-mode fibre, mode field radius w.
FiberMode gaussian_fiber_mode(const Grid& focal, double mode_field_radius);
// Mode field radius of the Gaussian that maximises coupling of an unaberrated circular pupil of diameter D
// focused with focal length f at λ: β = π D w / (2 λ f) = 1.1209 (η = 0.8145).
double matched_mode_field_radius(double diameter, double focal_length, double wavelength);
// Gram matrix G_jk = Σ M_j M_k δ² of sampled modes.
std::vector<double> mode_gram_matrix(const std::vector<FiberMode>& modes, double pixel_area);

}  // namespace sapps
