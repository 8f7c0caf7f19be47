#pragma once
// The tip-tilt measure of a detector image (the reference's tilt penalty): the imbalance of the light
// in the edge bands, |left − right| / total + |bottom − top| / total, each band `edge` pixels wide
// on an n × n image; 0 for an image symmetric under both flips, and for no light at all.
#include <cmath>
#include <vector>

namespace sapps {

inline double edge_band_tilt(const std::vector<double>& image, int n, int edge) {
  double total = 0, left = 0, right = 0, low = 0, high = 0;
  for (int iy = 0; iy < n; ++iy)
    for (int ix = 0; ix < n; ++ix) {
      const double p = image[iy * n + ix];
      total += p;
      if (ix < edge) left += p;
      if (ix >= n - edge) right += p;
      if (iy < edge) low += p;
      if (iy >= n - edge) high += p;
    }
  if (total <= 0) return 0;
  return std::fabs(left - right) / total + std::fabs(low - high) / total;
}

}  // namespace sapps
