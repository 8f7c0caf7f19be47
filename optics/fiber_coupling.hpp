#pragma once
// The power a fibre guides from a focal-plane field, given the field's overlaps o_j with the fibre's
// guided modes on the focal grid: P = Σ_jk conj(o_j) o_k H_jk with H_jk = G_jk exp(i(β_k − β_j) L).
// G (the modes' Gram matrix on the grid) accounts for modes that are not exactly orthonormal there,
// the phase factor for their walk-off over the fibre length L (the reference's LP-mode fibre). One
// Gaussian mode: P = G_00 |o_0|².
#include <complex>
#include <cstddef>
#include <vector>

#include "optics/fiber_modes.hpp"

namespace sapps {

class FiberCoupling {
 public:
  FiberCoupling() = default;
  // pixel_area: of the focal grid the modes are sampled on; length: the fibre's, in metres.
  FiberCoupling(const std::vector<FiberMode>& modes, double pixel_area, double length);
  double power(const std::complex<double>* overlaps) const;  // overlaps: one per mode

 private:
  size_t n_ = 0;
  std::vector<std::complex<double>> form_;  // H, n × n
};

}  // namespace sapps
