#include "rl/regularisers.hpp"

#include <cmath>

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

std::pair<torch::Tensor, torch::Tensor> sapps_epsilons(const SappsConfig& c, int64_t B, Rng& rng) {
  const bool constant = c.epsilon == "constant";
  torch::Tensor e1 = torch::empty({B}, torch::kFloat32), e2 = torch::empty({B}, torch::kFloat32);
  float* p1 = e1.data_ptr<float>();
  float* p2 = e2.data_ptr<float>();
  for (int64_t k = 0; k < B; ++k) {
    p1[k] = float(c.eta * (constant ? 1.0 : std::fabs(rng.normal())));
    p2[k] = float(c.eta * (constant ? 1.0 : std::fabs(rng.normal())));
  }
  return {e1, e2};
}

torch::Tensor caps_perturbed_states(const torch::Tensor& s, const CapsConfig& c, int stack, int frame_obs_dim, Rng& rng) {
  const int64_t B = s.size(0), S = s.size(1);
  const int64_t noisy = (c.noise_on == "observations" && stack > 0) ? int64_t(stack) * frame_obs_dim : S;
  torch::Tensor noise = torch::zeros({B, S}, torch::kFloat32);
  float* p = noise.data_ptr<float>();
  for (int64_t k = 0; k < B; ++k)
    for (int64_t j = 0; j < noisy; ++j) p[k * S + j] = float(c.sigma * rng.normal());
  return s + noise;
}

}  // namespace sapps
