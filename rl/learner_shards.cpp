#include "rl/learner_shards.hpp"

#include <algorithm>
#include <cmath>

namespace sapps {

std::vector<ShardRows> split_minibatch(int64_t len, int shards, double actor_cost) {
  const double total = double(len) * (actor_cost + 1.0);
  std::vector<int64_t> a(size_t(shards) + 1), c(size_t(shards) + 1);
  for (int h = 0; h <= shards; ++h) {
    const double cut = total * h / shards;
    a[size_t(h)] = std::clamp<int64_t>(std::llround(cut / actor_cost), 0, len);
    c[size_t(h)] = std::clamp<int64_t>(std::llround(cut - double(len) * actor_cost), 0, len);
  }
  a[size_t(shards)] = c[size_t(shards)] = len;
  std::vector<ShardRows> out(static_cast<size_t>(shards));
  for (int h = 0; h < shards; ++h)
    out[size_t(h)] = {a[size_t(h)], a[size_t(h) + 1] - a[size_t(h)], c[size_t(h)], c[size_t(h) + 1] - c[size_t(h)]};
  return out;
}

std::vector<torch::Tensor> sum_shard_gradients(std::vector<std::vector<torch::Tensor>>& grads, ThreadPool& pool) {
  const int shards = int(grads.size());
  const size_t params = grads.empty() ? 0 : grads[0].size();
  std::vector<int> first(params, -1);
  for (size_t i = 0; i < params; ++i)
    for (int q = 0; q < shards && first[i] < 0; ++q)
      if (grads[size_t(q)][i].defined()) first[i] = q;
  pool.parallel_for(shards, [&](int h) {
    for (size_t i = 0; i < params; ++i) {
      if (first[i] < 0) continue;
      torch::Tensor& g0 = grads[size_t(first[i])][i];
      const size_t n = size_t(g0.numel()), lo = n * size_t(h) / size_t(shards), hi = n * size_t(h + 1) / size_t(shards);
      float* out = g0.data_ptr<float>();
      for (int q = first[i] + 1; q < shards; ++q) {
        if (!grads[size_t(q)][i].defined()) continue;
        const float* in = grads[size_t(q)][i].data_ptr<float>();
        for (size_t e = lo; e < hi; ++e) out[e] += in[e];
      }
    }
  });
  std::vector<torch::Tensor> out(params);
  for (size_t i = 0; i < params; ++i)
    if (first[i] >= 0) out[i] = grads[size_t(first[i])][i];
  return out;
}

}  // namespace sapps
