#pragma once
// The arithmetic of Adam (torch.optim.Adam: no weight decay, no amsgrad) in one pass over a
// parameter tensor, with the gradient-norm clip's factor folded in. Torch-free, so that it is
// compiled with -fno-math-errno and vectorised (rl/adam_kernel.cpp).
#include <cstddef>
#include <cstdint>

namespace sapps {

struct AdamStep {
  float lr = 1e-3f, beta1 = 0.9f, beta2 = 0.999f, eps = 1e-8f;
  float grad_scale = 1.0f;  // the clip factor (1 when the gradient norm is within bounds)
  int64_t step = 1;         // 1 on the first update
};

// Σ g² over n values, accumulated in double (the gradient norm of the clip).
double adam_sum_of_squares(const float* g, size_t n);

// m ← β1·m + (1−β1)·s·g;  v ← β2·v + (1−β2)·(s·g)²;  p ← p − lr/(1−β1ᵗ) · m / (√v/√(1−β2ᵗ) + ε).
void adam_update(float* p, const float* g, float* m, float* v, size_t n, const AdamStep& a);

}  // namespace sapps
