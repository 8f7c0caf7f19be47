#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "core/error.hpp"
#include "rl/gae.hpp"

namespace sapps {
namespace {

// γ = 0.5, λ = 0.75 (γλ = 0.375): every number below is exact in float.
// t:          0     1        2     3        4
// r:          1     2        3     4        5
// V(s):       0.5   1.0      1.5   2.0      2.5
// V(s'):      1.0   4.0      2.0   100.0    3.0
// flags:      -     trunc    -     term     - (last index)
// δ_t = r + γ·V(s')·(1 − term) − V(s):
//   δ0 = 1 + 0.5 − 0.5 = 1;  δ1 = 2 + 2 − 1 = 3 (a truncation still bootstraps);  δ2 = 3 + 1 − 1.5 = 2.5;
//   δ3 = 4 − 2 = 2 (terminated: V(s') = 100 ignored);  δ4 = 5 + 1.5 − 2.5 = 4 (the last index bootstraps).
// adv_t = δ_t + γλ·(1 − end_t)·adv_{t+1}:
//   adv4 = 4 (end: last index);  adv3 = 2 (end: terminated);  adv2 = 2.5 + 0.375·2 = 3.25;
//   adv1 = 3 (end: truncated);  adv0 = 1 + 0.375·3 = 2.125.
// returns = adv + V(s) = 2.625, 4, 4.75, 4, 6.5.
TEST(Gae, HandWorkedExampleWithTruncationAndTermination) {
  const std::vector<float> rewards = {1, 2, 3, 4, 5};
  const std::vector<float> values = {0.5f, 1.0f, 1.5f, 2.0f, 2.5f};
  const std::vector<float> next_values = {1.0f, 4.0f, 2.0f, 100.0f, 3.0f};
  const std::vector<uint8_t> terminated = {0, 0, 0, 1, 0};
  const std::vector<uint8_t> truncated = {0, 1, 0, 0, 0};
  std::vector<float> adv(5), ret(5);
  compute_gae(rewards.data(), values.data(), next_values.data(), terminated.data(), truncated.data(), 5,
              0.5, 0.75, adv.data(), ret.data());
  EXPECT_EQ(adv, (std::vector<float>{2.125f, 3.0f, 3.25f, 2.0f, 4.0f}));
  EXPECT_EQ(ret, (std::vector<float>{2.625f, 4.0f, 4.75f, 4.0f, 6.5f}));
}

// Two env sub-buffers back to back, each passed on its own: the first's last index bootstraps from
// its V(s') and its recursion stops there, whatever the second env holds.
// Env 0, γ = 0.5, λ = 1, no episode end inside: δ = (0, 0, 1 + 0.5·2 = 2), adv = (0.5, 1, 2).
TEST(Gae, SubBufferLastIndexBootstrapsAndCutsTheRecursion) {
  const std::vector<float> rewards = {0, 0, 1, 50, 60};
  const std::vector<float> values = {0, 0, 0, 7, 8};
  const std::vector<float> next_values = {0, 0, 2, 9, 10};
  const std::vector<uint8_t> none(5, 0);
  std::vector<float> adv(5, -1), ret(5, -1);
  compute_gae(rewards.data(), values.data(), next_values.data(), none.data(), none.data(), 3, 0.5, 1.0,
              adv.data(), ret.data());
  EXPECT_EQ(adv, (std::vector<float>{0.5f, 1.0f, 2.0f, -1.0f, -1.0f}));  // writes only T entries
  EXPECT_EQ(ret, (std::vector<float>{0.5f, 1.0f, 2.0f, -1.0f, -1.0f}));

  // Env 1 on its own: δ3 = 50 + 4.5 − 7 = 47.5, δ4 = 60 + 5 − 8 = 57, adv3 = 47.5 + 0.5·57 = 76.
  compute_gae(rewards.data() + 3, values.data() + 3, next_values.data() + 3, none.data(), none.data(), 2,
              0.5, 1.0, adv.data() + 3, ret.data() + 3);
  EXPECT_EQ(adv, (std::vector<float>{0.5f, 1.0f, 2.0f, 76.0f, 57.0f}));
  EXPECT_EQ(ret, (std::vector<float>{0.5f, 1.0f, 2.0f, 83.0f, 65.0f}));
}

// λ = 1 and no end inside: the return at 0 is the discounted reward sum bootstrapped at the end,
// whatever the values: 1 + 0.5·2 + 0.25·3 + 0.125·4 + 0.0625·8 = 3.75.
TEST(Gae, LambdaOneGivesTheBootstrappedMonteCarloReturn) {
  const std::vector<float> rewards = {1, 2, 3, 4};
  const std::vector<float> values = {0.3f, -1.7f, 2.9f, 0.1f};
  const std::vector<float> next_values = {-1.7f, 2.9f, 0.1f, 8.0f};
  const std::vector<uint8_t> none(4, 0);
  std::vector<float> adv(4), ret(4);
  compute_gae(rewards.data(), values.data(), next_values.data(), none.data(), none.data(), 4, 0.5, 1.0,
              adv.data(), ret.data());
  EXPECT_NEAR(ret[0], 3.75f, 1e-6);
  EXPECT_NEAR(ret[2], 3 + 0.5 * 4 + 0.25 * 8, 1e-6);
}

TEST(Gae, ATerminalNextValueNeverLeaksIn) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<float> rewards = {1, 2}, values = {0, 0}, next_values = {nan, 1};
  const std::vector<uint8_t> terminated = {1, 0}, truncated = {0, 0};
  std::vector<float> adv(2), ret(2);
  compute_gae(rewards.data(), values.data(), next_values.data(), terminated.data(), truncated.data(), 2,
              0.9, 0.9, adv.data(), ret.data());
  EXPECT_EQ(adv[0], 1.0f);
  EXPECT_FLOAT_EQ(adv[1], 2.9f);
}

TEST(Gae, NegativeLengthIsRejected) {
  float x = 0;
  uint8_t f = 0;
  EXPECT_THROW(compute_gae(&x, &x, &x, &f, &f, -1, 0.9, 0.9, &x, &x), InputError);
}

}  // namespace
}  // namespace sapps
