// Zernike modes above radial order 10: the recurrence path of zernike_basis against the closed
// form, their RMS normalisation on a fine grid, and a 1000-mode DM that builds in seconds (issue 11:
// dm.num_modes = 1000 took > 150 s through the unstable monomial form).
#include <gtest/gtest.h>

#include <cmath>

#include "optics/grid.hpp"
#include "optics/modal_dm.hpp"
#include "optics/zernike.hpp"

namespace {

using namespace sapps;

TEST(ZernikeHighOrder, RecurrenceMatchesTheClosedFormAboveTheMonomialOrders) {
  const Grid g = Grid::symmetric(64, 1.0);
  const int first = 67;  // Noll 67: n = 11, the first order past the polynomial form; 40 modes to n = 13
  const auto modes = zernike_basis(g, 40, 1.0, first);
  double worst = 0;
  for (int k = 0; k < 40; ++k) {
    ASSERT_GT(noll_to_nm(first + k).first, kZernikeMaxPolynomialOrder);
    for (int iy = 0; iy < g.n; ++iy)
      for (int ix = 0; ix < g.n; ++ix)
        worst = std::max(worst, std::abs(modes[size_t(k)][size_t(iy * g.n + ix)] -
                                         zernike_value(first + k, g.coord(ix), g.coord(iy), 1.0)));
  }
  EXPECT_LT(worst, 1e-9);
}

TEST(ZernikeHighOrder, ModesOfOrderFortyAreRmsNormalisedOnAFineGrid) {
  const Grid g = Grid::symmetric(512, 1.0);
  for (int j : {300, 861, 990}) {  // n = 23, 40, 43
    const auto mode = zernike_basis(g, 1, 1.0, j)[0];
    double s = 0;
    int inside = 0;
    for (int iy = 0; iy < g.n; ++iy)
      for (int ix = 0; ix < g.n; ++ix)
        if (std::hypot(g.coord(ix), g.coord(iy)) < 0.5) s += mode[size_t(iy * g.n + ix)] * mode[size_t(iy * g.n + ix)], ++inside;
    EXPECT_NEAR(std::sqrt(s / inside), 1.0, 0.02) << "Noll " << j;  // the grid's edge pixels limit it
  }
}

TEST(ZernikeHighOrder, AThousandModeMirrorHasNoPolynomialFormAndAGramOfItsModes) {
  const Grid g = Grid::symmetric(48, 1.0);
  std::vector<double> aperture(g.size(), 1.0);
  const ModalDm dm(zernike_dm_basis(g, aperture, 1.0, 1000, 1, ModeNormalisation::rms_in_aperture));
  EXPECT_FALSE(dm.has_polynomial());
  // surface_std_full_grid (from the Gram matrix) against the surface itself.
  std::vector<double> a(1000, 0.0), surface(g.size());
  for (int j = 0; j < 1000; j += 37) a[size_t(j)] = 0.01 * (j % 5 - 2);
  dm.surface(a.data(), surface.data());
  double mean = 0, second = 0;
  for (double v : surface) mean += v / double(g.size()), second += v * v / double(g.size());
  EXPECT_NEAR(dm.surface_std_full_grid(a.data()), std::sqrt(second - mean * mean), 1e-12);
}

}  // namespace
