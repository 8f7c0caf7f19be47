// The fused Adam + gradient-norm clip against torch's own (torch::optim::Adam after
// torch::nn::utils::clip_grad_norm_) on the same parameters and gradients.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "core/thread_pool.hpp"
#include "rl/adam.hpp"

namespace sapps {
namespace {

// Ten steps on two tensors with gradients of a fixed quadratic loss; `clip` bounds the global norm.
void expect_same_as_torch(double clip, double lr_b) {
  torch::manual_seed(3);
  const torch::Tensor a0 = torch::randn({37, 5}), b0 = torch::randn({11});
  torch::Tensor a1 = a0.clone().requires_grad_(), b1 = b0.clone().requires_grad_();
  torch::Tensor a2 = a0.clone().requires_grad_(), b2 = b0.clone().requires_grad_();
  std::vector<torch::optim::OptimizerParamGroup> groups;
  groups.emplace_back(std::vector<torch::Tensor>{a1}, std::make_unique<torch::optim::AdamOptions>(1e-2));
  groups.emplace_back(std::vector<torch::Tensor>{b1}, std::make_unique<torch::optim::AdamOptions>(lr_b));
  torch::optim::Adam reference(std::move(groups), torch::optim::AdamOptions(1e-2));
  Adam ours({{{a2}, 1e-2}, {{b2}, lr_b}});
  auto loss = [](const torch::Tensor& a, const torch::Tensor& b, int k) {
    return (a * a * double(k + 1)).sum() + (b - 3.0).pow(2).sum() * 50.0;
  };
  for (int k = 0; k < 10; ++k) {
    reference.zero_grad();
    loss(a1, b1, k).backward();
    if (clip > 0) torch::nn::utils::clip_grad_norm_(std::vector<torch::Tensor>{a1, b1}, clip);
    reference.step();
    ours.zero_grad();
    loss(a2, b2, k).backward();
    ours.step(clip);
  }
  EXPECT_TRUE(torch::allclose(a1, a2, 1e-5, 1e-7)) << (a1 - a2).abs().max().item<float>();
  EXPECT_TRUE(torch::allclose(b1, b2, 1e-5, 1e-7)) << (b1 - b2).abs().max().item<float>();
  EXPECT_GT((a2 - a0).abs().max().item<float>(), 1e-3);  // it moved
}

TEST(Adam, MatchesTorchWithoutClip) { expect_same_as_torch(0.0, 1e-2); }
TEST(Adam, MatchesTorchWithTheNormClipAndTwoLearningRates) { expect_same_as_torch(0.5, 3e-3); }

// The update writes through data_ptr; it must still bump the version counter of every parameter it
// changed, as an in-place op would (LipsNet's Gram cache keys on it), and leave the others alone.
TEST(Adam, AStepBumpsTheVersionOfTheParametersItChanged) {
  torch::Tensor p = torch::ones({4}).requires_grad_(), q = torch::ones({3}).requires_grad_();
  Adam a({{{p, q}, 0.1}});
  ThreadPool pool(2);
  for (int parts : {1, 2}) {
    a.zero_grad();
    (p * p).sum().backward();  // q has no gradient
    const int64_t vp = p._version(), vq = q._version();
    if (parts == 1) a.step(0); else a.step(0, pool);
    EXPECT_GT(p._version(), vp) << parts << " part(s)";
    EXPECT_EQ(q._version(), vq) << parts << " part(s)";
  }
}

TEST(Adam, StateRoundTripsThroughAnArchive) {
  torch::Tensor p = torch::ones({4}).requires_grad_();
  Adam a({{{p}, 0.1}});
  (p * p).sum().backward();
  a.step(0);
  torch::serialize::OutputArchive out;
  a.save(out);
  std::ostringstream os;
  out.save_to(os);
  torch::Tensor q = p.detach().clone().requires_grad_();
  Adam b({{{q}, 0.1}});
  torch::serialize::InputArchive in;
  std::istringstream is(os.str());
  in.load_from(is);
  b.load(in);
  for (Adam* o : {&a, &b}) {
    o->zero_grad();
  }
  (p * p).sum().backward();
  (q * q).sum().backward();
  a.step(0);
  b.step(0);
  EXPECT_TRUE(torch::equal(p, q));
  torch::Tensor r = torch::ones({5}).requires_grad_();
  Adam c({{{r}, 0.1}});
  torch::serialize::InputArchive in2;
  std::istringstream is2(os.str());
  in2.load_from(is2);
  EXPECT_THROW(c.load(in2), std::runtime_error);
}

}  // namespace
}  // namespace sapps
