// How PPO's learner shards cut a minibatch and add up their gradients (rl/learner_shards.hpp).
#include <gtest/gtest.h>

#include "rl/learner_shards.hpp"

namespace sapps {
namespace {

TEST(LearnerShards, OneShardHasEverything) {
  const auto s = split_minibatch(128, 1, 2.0);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].actor_from, 0);
  EXPECT_EQ(s[0].actor_n, 128);
  EXPECT_EQ(s[0].critic_from, 0);
  EXPECT_EQ(s[0].critic_n, 128);
}

TEST(LearnerShards, TwoShardsSplitTheWorkEvenly) {
  // Equal costs: the actor on one shard, the critic on the other.
  auto s = split_minibatch(128, 2, 1.0);
  EXPECT_EQ(s[0].actor_n, 128);
  EXPECT_EQ(s[0].critic_n, 0);
  EXPECT_EQ(s[1].actor_n, 0);
  EXPECT_EQ(s[1].critic_n, 128);
  // SAPPS (two actor rows per sample): 96 pairs | 32 pairs and the critic, 192 rows' work each.
  s = split_minibatch(128, 2, 2.0);
  EXPECT_EQ(s[0].actor_n, 96);
  EXPECT_EQ(s[0].critic_n, 0);
  EXPECT_EQ(s[1].actor_from, 96);
  EXPECT_EQ(s[1].actor_n, 32);
  EXPECT_EQ(s[1].critic_n, 128);
}

TEST(LearnerShards, EveryRowOnceInOrder) {
  for (int shards = 1; shards <= 5; ++shards)
    for (int64_t len : {1, 2, 7, 101, 128, 144, 256})
      for (double cost : {0.5, 1.0, 4.0 / 3.0, 2.0, 3.0, 10.7}) {
        const auto s = split_minibatch(len, shards, cost);
        ASSERT_EQ(s.size(), size_t(shards));
        int64_t actor = 0, critic = 0;
        for (const ShardRows& r : s) {
          EXPECT_EQ(r.actor_from, actor) << shards << " " << len << " " << cost;
          EXPECT_EQ(r.critic_from, critic);
          EXPECT_GE(r.actor_n, 0);
          EXPECT_GE(r.critic_n, 0);
          actor += r.actor_n, critic += r.critic_n;
        }
        EXPECT_EQ(actor, len);
        EXPECT_EQ(critic, len);
      }
}

TEST(LearnerShards, GradientsAddUpInShardOrderAndAbsentOnesStayAbsent) {
  std::vector<std::vector<torch::Tensor>> g(3);
  g[0] = {torch::full({5}, 1.0f), torch::Tensor(), torch::Tensor()};
  g[1] = {torch::full({5}, 2.0f), torch::full({3}, 5.0f), torch::Tensor()};
  g[2] = {torch::Tensor(), torch::full({3}, 7.0f), torch::Tensor()};
  ThreadPool three(3);
  const auto sum = sum_shard_gradients(g, three);
  ASSERT_EQ(sum.size(), 3u);
  EXPECT_TRUE(torch::equal(sum[0], torch::full({5}, 3.0f)));
  EXPECT_TRUE(torch::equal(sum[1], torch::full({3}, 12.0f)));
  EXPECT_FALSE(sum[2].defined());
  EXPECT_TRUE(sum[0].is_same(g[0][0])) << "summed in place into the first shard's tensor";
}

}  // namespace
}  // namespace sapps
