#pragma once
// A square n×n grid seen rotated about its centre by an angle θ: out(r) += w · in(R(−θ)·r), by
// bilinear interpolation (samples past the grid's edge take the edge's value; a circular aperture
// inscribed in the grid reaches at most half a pixel past the outermost pixel centres). A multiple
// of 90° is an exact permutation. Used to give a frozen-flow layer, which moves along its own +x,
// a wind direction of its own (optics/layered_atmosphere.hpp).
#include <cstdint>
#include <vector>

namespace sapps {

class GridRotation {
 public:
  GridRotation() = default;  // the identity
  GridRotation(int n, double angle);
  double angle() const { return angle_; }
  bool identity() const { return quarter_turns_ == 0 && corners_.empty(); }
  // out[k] += w · (in seen rotated)[k], both n×n row-major (row = y, column = x).
  template <class Real>
  void add(const Real* in, Real w, Real* out) const;

 private:
  int n_ = 0;
  double angle_ = 0;
  int quarter_turns_ = 0;           // an exact multiple of 90°: 1, 2 or 3 quarter turns (0: see corners_)
  std::vector<int32_t> corners_;    // per output pixel: the top-left of its 2×2 source cell
  std::vector<float> weights_;      // per output pixel: the cell's x and y fractions
};

}  // namespace sapps
