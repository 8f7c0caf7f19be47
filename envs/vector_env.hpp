#pragma once
// N envs stepped together on a fixed thread pool (EnvPool's spec vs execution split: the envs are
// built elsewhere, this only runs them). Each env owns its random streams and is stepped by exactly
// one thread, so results do not depend on the number of threads. An env whose episode ends is
// reset in the same call; its last observation is kept in final_obs.
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "core/thread_pool.hpp"
#include "envs/env.hpp"

namespace sapps {

struct VectorStep {
  std::vector<double> obs;        // N x obs_dim (after autoreset)
  std::vector<double> rewards;    // N
  std::vector<uint8_t> terminated, truncated;
  std::vector<std::vector<double>> final_obs;  // the ended episodes' last observations (empty otherwise)
  std::vector<Info> infos;
};

class VectorEnv {
 public:
  VectorEnv(std::vector<std::unique_ptr<Env>> envs, int num_threads);
  int size() const { return int(envs_.size()); }
  int num_threads() const { return pool_.size(); }
  const Box& observation_space() const { return envs_[0]->observation_space(); }
  const Box& action_space() const { return envs_[0]->action_space(); }
  Env& env(int i) { return *envs_[i]; }
  // Resets all envs; with a seed, env i restarts its streams from (seed, i).
  void reset(std::optional<uint64_t> seed, std::vector<double>& obs, std::vector<Info>& infos);
  // actions: N x action_dim, row-major.
  void step(const std::vector<double>& actions, VectorStep& out);

 private:
  std::vector<std::unique_ptr<Env>> envs_;
  ThreadPool pool_;
  int obs_dim_, act_dim_;
};

}  // namespace sapps
