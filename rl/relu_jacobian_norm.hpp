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

#include <cstdint>
#include <mutex>
#include <vector>

namespace sapps {

// G = W1 W1ᵀ (symmetrised) of the last weight version seen: the rollout's passes, the old
// log-probabilities' and the fluctuation measure's μ(s′) run on weights that the loss pass already
// squared (640 → 213 for the AO combiner: 58 MFLOP a call). Keyed by the weight tensor, its storage
// and its version counter (an optimiser step or a load bumps it); safe for shards on two threads.
class GramCache {
 public:
  torch::Tensor find(const torch::Tensor& w1) const;  // undefined if w1 changed since the last store
  void store(const torch::Tensor& w1, const torch::Tensor& g);

 private:
  mutable std::mutex mutex_;
  const void* weight_ = nullptr;
  const void* data_ = nullptr;
  int64_t version_ = -1;
  torch::Tensor g_;
};

// weights: W1 … Wn (Wk: Fk × Fk−1); masks: the pre-activation masks of every layer (B × Fk, any
// dtype, nonzero = active). Returns B values of ‖J‖_F², differentiable in every Wk (also W1, through
// G). float32 and float64. With a cache, G is taken from it when W1 needs no gradient and is
// unchanged, and stored in it when computed.
torch::Tensor relu_mlp_jacobian_sq_norm(const std::vector<torch::Tensor>& weights,
                                        const std::vector<torch::Tensor>& masks, GramCache* cache = nullptr);

}  // namespace sapps
