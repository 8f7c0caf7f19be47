#pragma once
// Zernike polynomials in Noll order, RMS-normalised over the unit disk (HCIPy's convention):
// Z(n, m) = sqrt(n+1) R_n^m(ρ) · {1 (m=0), √2 cos(mθ) (m>0), √2 sin(|m|θ) (m<0)}, zero for ρ >= 1.
#include <utility>
#include <vector>

#include "optics/grid.hpp"

namespace sapps {

// Radial orders up to this are evaluated as exact polynomials in (x, y) (zernike_polynomial); above,
// the monomial coefficients grow like C(n, n/2) and cancel (n = 44: ~1e12), so zernike_basis takes
// the radial part from Kintner's three-term recurrence (stable, O(n) per pixel) and a modal DM of
// such modes has no polynomial form.
constexpr int kZernikeMaxPolynomialOrder = 10;

// Noll index j >= 1 -> (n, m).
std::pair<int, int> noll_to_nm(int j);
// Radial polynomial R_n^|m|(rho).
double zernike_radial(int n, int m, double rho);
// Value of Noll mode j at (x, y) for a disk of diameter D (0 outside, strict 2r < D).
double zernike_value(int j, double x, double y, double diameter);
// Modes j = first..first+count-1 sampled on the grid; result[k] is a full n*n map.
std::vector<std::vector<double>> zernike_basis(const Grid& grid, int count, double diameter, int first = 1);

}  // namespace sapps

namespace sapps {
// Noll mode j on the unit disk as a polynomial in (x, y): coefficients c[a*(degree+1)+b] of x^a y^b,
// degree >= n(j). Exact (integer binomial expansion), for the fast mirror-surface evaluation.
std::vector<double> zernike_polynomial(int j, int degree);
}  // namespace sapps
