#pragma once
// A square, regularly sampled 2-D grid. Fields on it are flat arrays in C order with x varying
// fastest: index = iy * n + ix (HCIPy's convention). Pixel centres are x_k = (k - origin) * delta.
#include <cmath>
#include <vector>

namespace sapps {

struct Grid {
  int n = 0;            // samples per axis
  double delta = 0;     // spacing (metres, or radians for angular grids)
  double origin = 0;    // fractional index of the coordinate zero

  // Symmetric grid of n samples over `extent` (HCIPy make_pupil_grid): no sample at 0 for even n.
  static Grid symmetric(int n, double extent) { return {n, extent / n, 0.5 * (n - 1)}; }
  // Grid with a sample at the origin, index n/2 (HCIPy make_focal_grid for even n).
  static Grid with_origin(int n, double delta) { return {n, delta, double(n / 2)}; }

  double coord(int k) const { return (k - origin) * delta; }
  int size() const { return n * n; }
  double pixel_area() const { return delta * delta; }
  double extent() const { return n * delta; }
  std::vector<double> coords() const {
    std::vector<double> c(n);
    for (int k = 0; k < n; ++k) c[k] = coord(k);
    return c;
  }
  bool is_symmetric() const { return std::abs(origin - 0.5 * (n - 1)) < 1e-12; }
};

}  // namespace sapps
