#pragma once
#include <vector>

#include "optics/grid.hpp"

namespace sapps {

// Binary circular aperture of diameter D: 1 where x^2 + y^2 <= (D/2)^2 at the pixel centre,
// 0 elsewhere (no anti-aliasing, as HCIPy's make_circular_aperture).
std::vector<double> circular_aperture(const Grid& grid, double diameter);

}  // namespace sapps
