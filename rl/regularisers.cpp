#include "rl/regularisers.hpp"

namespace sapps {

torch::Tensor safe_row_norm(const torch::Tensor& x) {
  const torch::Tensor sq = (x * x).sum(1);
  // The clamp keeps sqrt's derivative finite; torch::where then gives exactly 0 (value and
  // gradient) where the row is zero.
  return torch::where(sq > 0, torch::sqrt(sq.clamp_min(1e-38)), torch::zeros_like(sq));
}

torch::Tensor observation_distance(const torch::Tensor& s, const torch::Tensor& s_next, int stack, int obs_dim) {
  if (stack <= 0) return safe_row_norm(s_next - s);
  const auto B = s.size(0);
  const torch::Tensor d = (s_next.narrow(1, 0, int64_t(stack) * obs_dim) - s.narrow(1, 0, int64_t(stack) * obs_dim))
                              .reshape({B * stack, obs_dim});
  return safe_row_norm(d).reshape({B, stack}).mean(1);
}

torch::Tensor sapps_term(const torch::Tensor& mu, const torch::Tensor& mu_next, const torch::Tensor& distance,
                         const torch::Tensor& eps1, const torch::Tensor& eps2, double lambda, double c_hm) {
  const torch::Tensor dt = safe_row_norm(mu_next - mu) + eps1;
  const torch::Tensor dob = distance.detach() + eps2;
  return lambda * torch::abs(torch::log(c_hm * dt / dob)).mean();
}

torch::Tensor caps_term(const torch::Tensor& mu, const torch::Tensor& mu_next, const torch::Tensor& mu_perturbed,
                        double lambda_t, double lambda_s) {
  return (lambda_t * safe_row_norm(mu_next - mu) + lambda_s * safe_row_norm(mu - mu_perturbed)).mean();
}

torch::Tensor lipsnet_k_term(const torch::Tensor& k, double lambda) { return lambda * (k * k).mean(); }

}  // namespace sapps
