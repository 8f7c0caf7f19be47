#pragma once
// PPO's learner shards (train.learner_threads): how a minibatch is cut between threads, and how the
// threads' gradients are added up (included only by rl/*.cpp).
//
// A shard holds rows of the actor's pass and rows of the critic's. The two networks share nothing but
// the loss, so a shard may hold actor rows only, critic rows only, or some of each; the parts are cut
// so that each shard has the same share of the work, with larger products than halves of both (and,
// where a network lies on one shard, no gradients of it to add up). Each thread computes its shard's
// loss and takes its gradients with torch::autograd::grad (no shared .grad); the sums run in shard
// order, so the results depend on the shard count and not on the threads' timing.
#include <torch/torch.h>

#include <vector>

#include "core/thread_pool.hpp"

namespace sapps {

struct ShardRows {
  int64_t actor_from = 0, actor_n = 0, critic_from = 0, critic_n = 0;
};

// `len` actor rows costing `actor_cost` each, then `len` critic rows costing 1, in `shards` contiguous
// parts of equal cost. One shard: everything.
std::vector<ShardRows> split_minibatch(int64_t len, int shards, double actor_cost);

// Per parameter, the sum of the shards' gradients in shard order (undefined where no shard has one),
// added in place into the first shard's tensor that has one, each of the pool's `shards` threads a part
// of every tensor. grads[shard][parameter]: contiguous float32 or undefined.
std::vector<torch::Tensor> sum_shard_gradients(std::vector<std::vector<torch::Tensor>>& grads, ThreadPool& pool);

}  // namespace sapps
