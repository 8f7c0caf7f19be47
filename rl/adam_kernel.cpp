#include "rl/adam_kernel.hpp"

#include <cmath>

namespace sapps {

double adam_sum_of_squares(const float* g, size_t n) {
  // Eight float lanes summed per block of 1024, the blocks in double: vectorised, and no loss of
  // accuracy over the ~10⁶ values of a network.
  double total = 0;
  for (size_t b = 0; b < n; b += 1024) {
    const size_t e = b + 1024 < n ? b + 1024 : n;
    float lanes[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    size_t i = b;
    for (; i + 8 <= e; i += 8)
      for (int l = 0; l < 8; ++l) lanes[l] += g[i + l] * g[i + l];
    double block = 0;
    for (float l : lanes) block += double(l);
    for (; i < e; ++i) block += double(g[i]) * double(g[i]);
    total += block;
  }
  return total;
}

void adam_update(float* __restrict p, const float* __restrict g, float* __restrict m, float* __restrict v, size_t n,
                 const AdamStep& a) {
  const double bc1 = 1.0 - std::pow(double(a.beta1), double(a.step));
  const double bc2 = 1.0 - std::pow(double(a.beta2), double(a.step));
  const float step_size = float(double(a.lr) / bc1), inv_sqrt_bc2 = float(1.0 / std::sqrt(bc2));
  const float b1 = a.beta1, b2 = a.beta2, c1 = 1.0f - a.beta1, c2 = 1.0f - a.beta2, s = a.grad_scale, eps = a.eps;
  for (size_t i = 0; i < n; ++i) {
    const float gi = g[i] * s;
    const float mi = b1 * m[i] + c1 * gi;
    const float vi = b2 * v[i] + c2 * gi * gi;
    m[i] = mi;
    v[i] = vi;
    p[i] -= step_size * mi / (std::sqrt(vi) * inv_sqrt_bc2 + eps);
  }
}

}  // namespace sapps
