#pragma once
// ‖∂f/∂x‖_F² per sample of a ReLU MLP f(x) = relu(Wn … relu(W1 x + b1) … + bn), LipsNet's divisor
// (R§3.2), computed on the active units only (included only by rl/*.cpp).
//
// J = Dn Wn ⋯ D2 W2 D1 W1 with Dk the 0/1 masks of the pre-activations, so only the rows and columns
// of active units enter: with Q = Wn[an, an−1] ⋯ W2[a2, a1] (ak: the active units of layer k) and
// G = W1 W1ᵀ, ‖J‖_F² = Σ (Q G[a1, a1]) ⊙ Q. With about half the units active that is about an eighth
// of the dense batched products (B × F³ each), and the backward pass is written out here instead of
// being taped op by op: d/dQ = 2 Q G, d/dG[a1, a1] = Qᵀ Q, and the chain rule through the products
// of Q. The masks are constants (their derivative is zero almost everywhere).
#include <torch/torch.h>

#include <vector>

namespace sapps {

// weights: W1 … Wn (Wk: Fk × Fk−1); masks: the pre-activation masks of every layer (B × Fk, any
// dtype, nonzero = active). Returns B values of ‖J‖_F², differentiable in every Wk (also W1, through
// G). float32 and float64.
torch::Tensor relu_mlp_jacobian_sq_norm(const std::vector<torch::Tensor>& weights,
                                        const std::vector<torch::Tensor>& masks);

}  // namespace sapps
