#include "optics/grid_rotation.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace sapps {

GridRotation::GridRotation(int n, double angle) : n_(n), angle_(angle) {
  if (n < 2) throw InputError("grid rotation: the grid needs at least 2×2 pixels");
  // A multiple of a quarter turn (to 1e-12 rad) is a permutation: no interpolation, no smoothing.
  const double turns = angle / (M_PI / 2);
  const double nearest = std::round(turns);
  if (std::fabs(turns - nearest) < 1e-12) {
    quarter_turns_ = int(((long long)nearest % 4 + 4) % 4);
    return;
  }
  const double c = std::cos(angle), s = std::sin(angle), mid = 0.5 * (n - 1);
  corners_.resize(size_t(n) * n);
  weights_.resize(size_t(n) * n * 2);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      // The source of output pixel (x, y): R(−θ) about the centre.
      const double dx = x - mid, dy = y - mid;
      const double sx = std::clamp(mid + c * dx + s * dy, 0.0, double(n - 1));
      const double sy = std::clamp(mid - s * dx + c * dy, 0.0, double(n - 1));
      const int x0 = std::min(int(sx), n - 2), y0 = std::min(int(sy), n - 2);
      const size_t k = size_t(y) * n + x;
      corners_[k] = int32_t(y0 * n + x0);
      weights_[2 * k] = float(sx - x0);
      weights_[2 * k + 1] = float(sy - y0);
    }
}

template <class Real>
void GridRotation::add(const Real* in, Real w, Real* out) const {
  const int n = n_;
  if (!corners_.empty()) {
    for (size_t k = 0; k < corners_.size(); ++k) {
      const Real* p = in + corners_[k];
      const Real fx = Real(weights_[2 * k]), fy = Real(weights_[2 * k + 1]);
      const Real top = p[0] + fx * (p[1] - p[0]), bottom = p[n] + fx * (p[n + 1] - p[n]);
      out[k] += w * (top + fy * (bottom - top));
    }
    return;
  }
  // out(x, y) = in(R(−θ)(x, y)) about the centre: a quarter turn reads in(y, n−1−x) as (column, row).
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      int sx = x, sy = y;
      switch (quarter_turns_) {
        case 1: sx = y, sy = n - 1 - x; break;
        case 2: sx = n - 1 - x, sy = n - 1 - y; break;
        case 3: sx = n - 1 - y, sy = x; break;
        default: break;
      }
      out[size_t(y) * n + x] += w * in[size_t(sy) * n + sx];
    }
}

template void GridRotation::add<float>(const float*, float, float*) const;
template void GridRotation::add<double>(const double*, double, double*) const;

}  // namespace sapps
