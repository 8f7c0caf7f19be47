// SAPPS, CAPS and LipsNet's Jacobian norm against hand-computed values and finite differences.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>

#include "rl/networks.hpp"
#include "rl/regularisers.hpp"

namespace sapps {
namespace {

torch::Tensor t2(std::vector<double> v, int64_t rows, int64_t cols) {
  return torch::tensor(v, torch::kFloat64).reshape({rows, cols});
}

TEST(Sapps, ValueAndGradientByHand) {
  // Pair 1: ‖Δμ‖ = 5, d = 2. Pair 2: μ' = μ, ε1 = 1e-3, d = 0.5. λ = 0.5, c_hm = 2.
  torch::Tensor mu = t2({0, 0, 1, 1}, 2, 2).requires_grad_(true);
  torch::Tensor mu_next = t2({3, 4, 1, 1}, 2, 2).requires_grad_(true);
  const torch::Tensor d = torch::tensor({2.0, 0.5}, torch::kFloat64);
  const torch::Tensor eps1 = torch::tensor({0.0, 1e-3}, torch::kFloat64), eps2 = torch::zeros({2}, torch::kFloat64);
  const torch::Tensor j = sapps_term(mu, mu_next, d, eps1, eps2, 0.5, 2.0);
  const double expected = 0.5 * 0.5 * (std::fabs(std::log(2.0 * 5 / 2)) + std::fabs(std::log(2.0 * 1e-3 / 0.5)));
  EXPECT_NEAR(j.item<double>(), expected, 1e-14);
  j.backward();
  // ∂J/∂μ'_1 = λ/B · sign(ln(·)) · (1/DT) · Δμ/‖Δμ‖ = 0.25 · 0.2 · (0.6, 0.8); pair 2 has a zero subgradient.
  const auto g = mu_next.grad();
  EXPECT_NEAR(g[0][0].item<double>(), 0.03, 1e-14);
  EXPECT_NEAR(g[0][1].item<double>(), 0.04, 1e-14);
  EXPECT_EQ(g[1][0].item<double>(), 0.0);
  EXPECT_EQ(g[1][1].item<double>(), 0.0);
  EXPECT_NEAR(mu.grad()[0][0].item<double>(), -0.03, 1e-14);
  EXPECT_FALSE(torch::isnan(mu.grad()).any().item<bool>());
}

TEST(Sapps, NegativeLogFlipsTheGradient) {
  // c·DT/d < 1: the penalty pushes ‖Δμ‖ up, towards d/c.
  torch::Tensor mu = t2({0, 0}, 1, 2).requires_grad_(true);
  torch::Tensor mu_next = t2({0.3, 0.4}, 1, 2).requires_grad_(true);
  sapps_term(mu, mu_next, torch::tensor({10.0}, torch::kFloat64), torch::zeros({1}, torch::kFloat64),
             torch::zeros({1}, torch::kFloat64), 1.0, 1.0)
      .backward();
  EXPECT_NEAR(mu_next.grad()[0][0].item<double>(), -1.0 / 0.5 * 0.6, 1e-14);
}

TEST(Caps, ValueByHandAndGradientByFiniteDifferences) {
  auto f = [](const torch::Tensor& mu, const torch::Tensor& mn, const torch::Tensor& mp) {
    return caps_term(mu, mn, mp, 0.5, 0.25);
  };
  torch::Tensor mu = t2({0, 0, 1, 2}, 2, 2).requires_grad_(true);
  const torch::Tensor mn = t2({3, 4, 1, 2.5}, 2, 2), mp = t2({1, 0, 0, 2}, 2, 2);
  const torch::Tensor j = f(mu, mn, mp);
  // mean(0.5·5 + 0.25·1, 0.5·0.5 + 0.25·1) = (2.75 + 0.5) / 2
  EXPECT_NEAR(j.item<double>(), 1.625, 1e-14);
  j.backward();
  for (int i = 0; i < 4; ++i) {
    const double h = 1e-6;
    torch::Tensor up = mu.detach().clone().reshape({4}), dn = up.clone();
    up[i] += h;
    dn[i] -= h;
    const double fd = (f(up.reshape({2, 2}), mn, mp).item<double>() - f(dn.reshape({2, 2}), mn, mp).item<double>()) / (2 * h);
    EXPECT_NEAR(mu.grad().reshape({4})[i].item<double>(), fd, 1e-8) << "element " << i;
  }
}

TEST(ObservationDistance, MeanOverFramesOfThePerFrameNorm) {
  // stack 2, obs_dim 2, then two action values that the frame distance ignores.
  const torch::Tensor s = t2({1, 1, 0, 0, 9, 9}, 1, 6), s2 = t2({1, 1, 3, 4, 0, 0}, 1, 6);
  EXPECT_NEAR(observation_distance(s, s2, 2, 2).item<double>(), 2.5, 1e-14);
  EXPECT_NEAR(observation_distance(s, s2, 0, 2).item<double>(), std::sqrt(25.0 + 81 + 81), 1e-12);
}

TEST(SafeRowNorm, ZeroRowHasZeroGradient) {
  torch::Tensor x = torch::zeros({1, 3}, torch::kFloat64).requires_grad_(true);
  safe_row_norm(x).sum().backward();
  EXPECT_EQ(x.grad().abs().sum().item<double>(), 0.0);
}

TEST(LipsNet, JacobianFrobeniusNormMatchesFiniteDifferences) {
  torch::manual_seed(3);
  DenseStack f(std::vector<int>{5, 6, 4, 3}, "relu");
  f->to(torch::kFloat64);
  {
    torch::NoGradGuard ng;
    for (auto& l : f->layers) l->bias.fill_(0.3);  // most units active: a nontrivial Jacobian
  }
  const torch::Tensor x = torch::randn({4, 5}, torch::kFloat64);
  const torch::Tensor norm = relu_mlp_jacobian_frobenius(f, x);
  const double h = 1e-6;
  for (int b = 0; b < 4; ++b) {
    double sq = 0;
    for (int i = 0; i < 5; ++i) {
      torch::Tensor up = x.narrow(0, b, 1).clone(), dn = up.clone();
      up[0][i] += h;
      dn[0][i] -= h;
      const torch::Tensor col = (f->forward(up) - f->forward(dn)) / (2 * h);
      sq += (col * col).sum().item<double>();
    }
    EXPECT_NEAR(norm[b].item<double>(), std::sqrt(sq), 1e-7 * std::sqrt(sq) + 1e-12) << "sample " << b;
  }
}

TEST(LipsNet, JacobianNormIsDifferentiableInTheWeights) {
  torch::manual_seed(4);
  DenseStack f(std::vector<int>{3, 4, 4, 2}, "relu");
  f->to(torch::kFloat64);
  {
    torch::NoGradGuard ng;
    for (auto& l : f->layers) l->bias.fill_(0.5);
  }
  const torch::Tensor x = torch::randn({2, 3}, torch::kFloat64);
  relu_mlp_jacobian_frobenius(f, x).sum().backward();
  torch::Tensor w = f->layers[0]->weight;
  const double analytic = w.grad()[1][2].item<double>();
  const double h = 1e-6;
  double values[2];
  for (int s = 0; s < 2; ++s) {
    torch::NoGradGuard ng;
    w[1][2] += s == 0 ? h : -2 * h;
    values[s] = relu_mlp_jacobian_frobenius(f, x).sum().item<double>();
  }
  EXPECT_NEAR(analytic, (values[0] - values[1]) / (2 * h), 1e-6);
  EXPECT_NE(analytic, 0.0);
}

// The dense closed form (the one the active-unit version replaced), taped by LibTorch's autograd: P = Dn Wn ⋯ D1
// as batched B × F × F products, ‖J‖_F² = Σ (P W1 W1ᵀ) ⊙ P.
torch::Tensor dense_jacobian_sq_norm(const DenseStack& f, const torch::Tensor& x) {
  const auto& L = f->layers;
  std::vector<torch::Tensor> masks;
  torch::Tensor h = x;
  for (auto l : L) {
    const torch::Tensor z = l->forward(h);
    masks.push_back((z > 0).to(x.dtype()));
    h = torch::relu(z);
  }
  const int n = int(L.size());
  torch::Tensor p = torch::diag_embed(masks[n - 1]);
  for (int k = n - 1; k >= 1; --k) p = torch::matmul(p, L[k]->weight) * masks[k - 1].unsqueeze(1);
  const torch::Tensor gram = torch::matmul(L[0]->weight, L[0]->weight.t());
  return (torch::matmul(p, gram) * p).sum({1, 2});
}

// Values and weight gradients of the active-unit form against the dense autograd one, for 1 to 4
// layers and for the AO actor's combiner (640 → 213 → 213 → 213), float64 and float32.
TEST(LipsNet, ActiveUnitJacobianNormMatchesTheDenseAutogradForm) {
  struct Case {
    std::vector<int> sizes;
    torch::Dtype dtype;
    double tol;
  };
  const std::vector<Case> cases{{{7, 5}, torch::kFloat64, 1e-12},
                                {{9, 8, 6}, torch::kFloat64, 1e-12},
                                {{12, 10, 9, 7}, torch::kFloat64, 1e-12},
                                {{11, 9, 8, 7, 6}, torch::kFloat64, 1e-12},
                                {{20, 19, 17, 13}, torch::kFloat32, 1e-5},  // rows that are not whole 8-column steps
                                {{640, 213, 213, 213}, torch::kFloat64, 1e-10},
                                {{640, 213, 213, 213}, torch::kFloat32, 1e-5}};
  for (const Case& c : cases) {
    torch::manual_seed(int64_t(c.sizes.size() * 31 + c.sizes[0]));
    DenseStack f(c.sizes, "relu");
    f->to(c.dtype);
    {
      torch::NoGradGuard ng;
      for (auto& l : f->layers) l->bias.uniform_(-0.2, 0.4);  // some units off, most on
    }
    const torch::Tensor x = torch::randn({6, c.sizes[0]}, c.dtype);
    const torch::Tensor up = torch::rand({6}, c.dtype);  // a different weight per sample
    const torch::Tensor want = dense_jacobian_sq_norm(f, x);
    (want * up).sum().backward();
    std::vector<torch::Tensor> want_grad;
    for (auto& l : f->layers) want_grad.push_back(l->weight.grad().clone()), l->weight.mutable_grad().zero_();
    const torch::Tensor got = relu_mlp_jacobian_frobenius(f, x).pow(2);
    (got * up).sum().backward();
    const std::string label = std::to_string(c.sizes.size() - 1) + " layers from " + std::to_string(c.sizes[0]);
    EXPECT_LE(((got - want).abs() - c.tol * want.abs()).max().item<double>(), 1e-29) << label;  // got ≥ 1e-30: the clamp
    for (size_t k = 0; k < want_grad.size(); ++k) {
      const double scale = want_grad[k].abs().max().item<double>();
      ASSERT_GT(scale, 0.0) << label << ", layer " << k;
      EXPECT_LE((f->layers[k]->weight.grad() - want_grad[k]).abs().max().item<double>(), c.tol * scale)
          << label << ", layer " << k;
    }
  }
}

// Without gradient (the rollout), the same values and no tape.
TEST(LipsNet, ActiveUnitJacobianNormWithoutGradient) {
  torch::manual_seed(8);
  DenseStack f(std::vector<int>{10, 8, 8, 6}, "relu");
  f->to(torch::kFloat64);
  const torch::Tensor x = torch::randn({5, 10}, torch::kFloat64);
  const torch::Tensor with = relu_mlp_jacobian_frobenius(f, x);
  torch::NoGradGuard ng;
  const torch::Tensor without = relu_mlp_jacobian_frobenius(f, x);
  EXPECT_FALSE(without.requires_grad());
  EXPECT_EQ((with.detach() - without).abs().max().item<double>(), 0.0);
}

// The Gram cache: a pass without gradient reuses W1 W1ᵀ from the last pass on the same weights
// (bit for bit what it would compute), and a changed W1 (an optimiser step, in place) is squared anew.
TEST(LipsNet, GramCacheIsReusedOnlyForTheSameWeights) {
  torch::manual_seed(9);
  DenseStack f(std::vector<int>{10, 8, 8, 6}, "relu");
  f->to(torch::kFloat64);
  const torch::Tensor x = torch::randn({5, 10}, torch::kFloat64);
  GramCache cache;
  const torch::Tensor with_grad = relu_mlp_jacobian_frobenius(f, x, nullptr, &cache);  // stores G
  ASSERT_TRUE(cache.find(f->layers[0]->weight).defined());
  torch::NoGradGuard ng;
  EXPECT_EQ((relu_mlp_jacobian_frobenius(f, x, nullptr, &cache) - with_grad.detach()).abs().max().item<double>(), 0.0);
  f->layers[0]->weight.mul_(1.5);  // what Adam's in-place step does to the version counter
  EXPECT_FALSE(cache.find(f->layers[0]->weight).defined());
  const torch::Tensor fresh = relu_mlp_jacobian_frobenius(f, x);
  const torch::Tensor cached = relu_mlp_jacobian_frobenius(f, x, nullptr, &cache);
  EXPECT_GT((fresh - with_grad.detach()).abs().max().item<double>(), 1e-3);  // the change shows
  EXPECT_EQ((cached - fresh).abs().max().item<double>(), 0.0);
  // Another network's weights of the same shape do not hit this cache.
  DenseStack other(std::vector<int>{10, 8, 8, 6}, "relu");
  other->to(torch::kFloat64);
  EXPECT_FALSE(cache.find(other->layers[0]->weight).defined());
}

TEST(LipsNet, KRegulariser) {
  const torch::Tensor k = torch::tensor({1.0, 2.0, 3.0}, torch::kFloat64);
  EXPECT_NEAR(lipsnet_k_term(k, 0.1).item<double>(), 0.1 * 14.0 / 3.0, 1e-15);
}

TEST(Networks, ReferenceInitialisationAndShapes) {
  torch::manual_seed(0);
  NetworkConfig net;  // ao, H = 320
  StateLayout l{7 * (25 + 9), 7, 25, 9};
  ActorCritic ac(net, RegulariserConfig{}, LipsNetConfig{}, l, 9);
  const torch::Tensor s = torch::rand({3, l.state_dim});
  EXPECT_EQ(ac->mean(s).sizes(), (std::vector<int64_t>{3, 9}));
  EXPECT_EQ(ac->value(s).sizes(), (std::vector<int64_t>{3}));
  EXPECT_EQ(ac->actor->features(), 213);  // ⌊2·320/3⌋
  EXPECT_NEAR(ac->log_std[0].item<double>(), -0.5, 0);
  EXPECT_EQ(ac->mu->bias.abs().sum().item<double>(), 0.0);
  // Orthogonal with gain √2, then ×0.01: the rows of the mean layer have norm 0.01·√2.
  const torch::Tensor rows = ac->mu->weight.pow(2).sum(1).sqrt();
  EXPECT_NEAR(rows[0].item<double>(), 0.01 * std::sqrt(2.0), 1e-6);
  // The actor and critic are separate networks.
  EXPECT_FALSE(ac->actor->obs_head->layers[0]->weight.is_same(ac->critic->obs_head->layers[0]->weight));
}

TEST(Networks, LipsNetGlobalKStartsAtSoftplusOfKInit) {
  NetworkConfig net;
  net.hidden = 12;
  RegulariserConfig reg{"lipsnet_g"};
  LipsNetConfig lips;
  lips.k_init = 0.3;
  ActorCritic ac(net, reg, lips, StateLayout{2 * (4 + 2), 2, 4, 2}, 2);
  torch::Tensor k;
  (void)ac->mean(torch::rand({5, 12}), &k);
  EXPECT_EQ(k.sizes(), (std::vector<int64_t>{5, 1}));
  EXPECT_NEAR(k[0][0].item<double>(), std::log1p(std::exp(0.3)), 1e-6);
  EXPECT_EQ(ac->k_parameters().size(), 1u);
  EXPECT_EQ(ac->k_parameters().size() + ac->other_parameters().size(), ac->parameters().size());
}

}  // namespace
}  // namespace sapps
