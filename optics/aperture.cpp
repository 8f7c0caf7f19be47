#include "optics/aperture.hpp"

namespace sapps {

std::vector<double> circular_aperture(const Grid& grid, double diameter) {
  std::vector<double> mask(grid.size());
  const double r2 = 0.25 * diameter * diameter;
  for (int iy = 0; iy < grid.n; ++iy) {
    const double y = grid.coord(iy);
    for (int ix = 0; ix < grid.n; ++ix) {
      const double x = grid.coord(ix);
      mask[iy * grid.n + ix] = (x * x + y * y <= r2) ? 1.0 : 0.0;
    }
  }
  return mask;
}

}  // namespace sapps
