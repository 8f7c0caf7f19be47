#pragma once
// The smoothness terms PPO and the off-policy actors add to their losses, and the random draws they
// need (LibTorch; included only by rl/*.cpp).
// Each is a plain function of tensors, so tests can check values and gradients by hand.
#include <torch/torch.h>

#include <utility>

#include "core/rng.hpp"
#include "rl/ppo_config.hpp"

namespace sapps {

// ‖x‖₂ over dim 1 with a zero subgradient where x = 0 (as PyTorch's norm backward).
torch::Tensor safe_row_norm(const torch::Tensor& x);

// Observation distance of SAPPS: over the stacked observation frames (B × stack·obs_dim at the
// start of each state) the mean over frames of the per-frame L2 norm (the reference AO); with
// stack = 0 the L2 norm of the whole state difference.
torch::Tensor observation_distance(const torch::Tensor& s, const torch::Tensor& s_next, int stack, int obs_dim);

// SAPPS, thesis Eq. 3.10: λ·mean_i |ln(c_hm (‖μ'_i − μ_i‖ + ε1_i) / (d_i + ε2_i))|, d = the
// observation distance (a constant). eps1, eps2: B values (random half-normal or constant).
torch::Tensor sapps_term(const torch::Tensor& mu, const torch::Tensor& mu_next, const torch::Tensor& distance,
                         const torch::Tensor& eps1, const torch::Tensor& eps2, double lambda, double c_hm);

// CAPS: mean_i(λ_T ‖μ(s'_i) − μ(s_i)‖ + λ_S ‖μ(s_i) − μ(s̄_i)‖).
torch::Tensor caps_term(const torch::Tensor& mu, const torch::Tensor& mu_next, const torch::Tensor& mu_perturbed,
                        double lambda_t, double lambda_s);

// SAPPS's ε1, ε2 for B pairs: η·|N(0, 1)| drawn pair by pair (ε1_k, then ε2_k), or η itself with
// epsilon = constant.
std::pair<torch::Tensor, torch::Tensor> sapps_epsilons(const SappsConfig& c, int64_t B, Rng& rng);

// CAPS's s̄ ~ N(s, σ²): noise on the stacked observation frames of each row (noise_on = observations
// with stack > 0, the reference AO) or on the whole state, drawn row by row.
torch::Tensor caps_perturbed_states(const torch::Tensor& s, const CapsConfig& c, int stack, int frame_obs_dim, Rng& rng);

// LipsNet's regulariser λ·mean(K²).
torch::Tensor lipsnet_k_term(const torch::Tensor& k, double lambda);

}  // namespace sapps
