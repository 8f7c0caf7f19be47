// MuJoCo envs in a VectorEnv: one shared model, results independent of the number of threads,
// autoreset on termination and truncation.
#include "core/rng.hpp"
#include "envs/vector_env.hpp"
#include "tests/envs/mujoco_test_util.hpp"

namespace sapps {
namespace {
using namespace mujoco_test;

struct Trace {
  std::vector<double> obs, rewards;
  std::vector<uint8_t> terminated, truncated;
  int episode_ends = 0;
};

Trace run(const std::string& task, int num_envs, int threads, int steps) {
  MujocoConfig c = mujoco_defaults(task);
  c.max_episode_steps = 60;
  auto model = MujocoModel::load(mujoco_model_path(c), task);
  std::vector<std::unique_ptr<Env>> envs;
  for (int i = 0; i < num_envs; ++i) envs.push_back(MujocoEnv::create(model, c, i));
  VectorEnv vec(std::move(envs), threads);
  Trace tr;
  std::vector<Info> infos;
  vec.reset(7, tr.obs, infos);
  Rng rng(3);
  std::vector<double> actions(size_t(num_envs) * vec.action_space().size());
  VectorStep out;
  for (int s = 0; s < steps; ++s) {
    for (double& a : actions) a = rng.uniform(-1, 1);
    vec.step(actions, out);
    tr.obs.insert(tr.obs.end(), out.obs.begin(), out.obs.end());
    tr.rewards.insert(tr.rewards.end(), out.rewards.begin(), out.rewards.end());
    tr.terminated.insert(tr.terminated.end(), out.terminated.begin(), out.terminated.end());
    tr.truncated.insert(tr.truncated.end(), out.truncated.begin(), out.truncated.end());
    for (int i = 0; i < num_envs; ++i) tr.episode_ends += out.terminated[i] || out.truncated[i];
  }
  return tr;
}

TEST(MujocoVectorEnv, SameResultsForOneAndTwoThreads) {
  for (const std::string task : {"hopper", "ant", "halfcheetah"}) {
    SCOPED_TRACE(task);
    const Trace one = run(task, 4, 1, 150), two = run(task, 4, 2, 150);
    EXPECT_EQ(one.obs, two.obs);
    EXPECT_EQ(one.rewards, two.rewards);
    EXPECT_EQ(one.terminated, two.terminated);
    EXPECT_EQ(one.truncated, two.truncated);
    EXPECT_GE(one.episode_ends, 4);  // autoreset happened (60-step limit at least)
  }
}

// Env i of the vector env behaves as a lone env with index i.
TEST(MujocoVectorEnv, EnvIsItsLoneCounterpart) {
  const Trace vec = run("swimmer", 2, 2, 20);
  MujocoConfig c = mujoco_defaults("swimmer");
  auto lone = MujocoEnv::create(c, 1);
  std::vector<double> obs;
  Info info;
  lone->reset(7, obs, info);
  const int dim = int(obs.size());
  EXPECT_EQ(obs, std::vector<double>(vec.obs.begin() + dim, vec.obs.begin() + 2 * dim));
}

}  // namespace
}  // namespace sapps
