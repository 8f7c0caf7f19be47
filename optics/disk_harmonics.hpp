#pragma once
// Disk harmonics: eigenmodes of the Laplacian on a disk of diameter D, as HCIPy's
// make_disk_harmonic_basis(grid, num_modes, D, bc) builds them.
//
//   mode (n, m) = J_|m|(λ_{|m|,n} · 2r/D) · {cos(m θ) for m >= 0, sin(|m| θ) for m < 0},
//   θ = atan2(y, x), set to 0 outside the disk (pixel centre r <= D/2, as circular_aperture).
//
// λ_{m,n} is the n-th positive zero of J_m (Dirichlet) or of J_m' (Neumann; for m = 0 the
// trivial zero at x = 0 is not counted, as in scipy's jnp_zeros). So the Neumann set has no
// piston and starts with J_0(3.8317 · 2r/D).
//
// Order: HCIPy's get_disk_harmonic_orders_sorted, reproduced step by step. It is a frontier
// search started from (n=1, m=0): pop the candidate with the smallest λ², emit (n, -m) then
// (n, m) (only (n, 0) when m = 0), and add (n, m+1) and (n+1, m) as candidates. For Dirichlet
// this is the order of increasing λ. For Neumann it is not quite: (1,0) (λ = 3.83) comes first,
// before (1,±1) (λ = 1.84), because the search starts there.
//
// Normalisation, done numerically over the aperture pixels:
//   unit_rms          (default) mean of z² over the aperture pixels = 1 (as our Zernike modes);
//   unit_energy       Σ z² δ² = 1 over the aperture pixels (ehpor/hcipy's disk_harmonic.py
//                     stored here divides by sqrt(sum(z[mask]**2 * grid.weights[mask])));
//   unit_sum_squares  Σ z² = 1 (another HCIPy revision divides by sqrt(sum(z[mask]**2))).
// We could not pin which of the two HCIPy revisions is 0.6.0. The reference divides every
// mode by its peak-to-peak anyway (A§5.1), which cancels any normalisation.
#include <vector>

#include "optics/grid.hpp"

namespace sapps {

enum class DiskBoundary { dirichlet, neumann };
enum class DiskHarmonicNorm { unit_rms, unit_energy, unit_sum_squares };

struct DiskHarmonicOrder {
  int n = 1;          // radial index: which zero (1-based)
  int m = 0;          // azimuthal order; < 0 selects sin(|m|θ)
  double lambda = 0;  // the zero λ_{|m|,n}; the radial wavenumber is k = 2λ/D
};

// n-th positive zero (n >= 1) of J_m and of J_m' (m >= 0), to ~1e-13 relative, using
// std::cyl_bessel_j: a scan for sign changes, then bisection.
double bessel_j_zero(int m, int n);
double bessel_jp_zero(int m, int n);

// The first num_modes orders in HCIPy's order.
std::vector<DiskHarmonicOrder> disk_harmonic_orders(int num_modes, DiskBoundary bc);

// Value of one un-normalised mode at (x, y) (0 outside the disk).
double disk_harmonic_value(const DiskHarmonicOrder& order, double x, double y, double diameter);

// num_modes modes sampled on the grid; result[k] is a full n*n map, zero outside the disk.
std::vector<std::vector<double>> disk_harmonic_basis(const Grid& grid, int num_modes,
                                                     double diameter, DiskBoundary bc,
                                                     DiskHarmonicNorm norm = DiskHarmonicNorm::unit_rms);

}  // namespace sapps
