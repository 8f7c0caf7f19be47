// Speed of the MuJoCo locomotion envs: one env on one thread, and a VectorEnv of 16 envs on 1 and 2
// threads (items = env steps, so items_per_second is env steps per second).
#include <benchmark/benchmark.h>

#include <memory>

#include "core/rng.hpp"
#include "envs/mujoco/mujoco_env.hpp"
#include "envs/vector_env.hpp"

namespace sapps {
namespace {

const char* const kTasks[] = {"halfcheetah", "walker2d", "hopper", "ant", "swimmer", "reacher"};

void BM_MujocoStep(benchmark::State& state) {
  const std::string task = kTasks[state.range(0)];
  state.SetLabel(task);
  auto env = MujocoEnv::create(mujoco_defaults(task));
  std::vector<double> obs, action(env->action_space().size());
  Info info;
  env->reset(1, obs, info);
  Rng rng(2);
  Transition t;
  for (auto _ : state) {
    for (double& a : action) a = rng.uniform(-1, 1);
    env->step(action, t);
    if (t.terminated || t.truncated) env->reset(std::nullopt, obs, info);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_MujocoStep)->ArgName("task")->DenseRange(0, 5)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_MujocoVectorStep(benchmark::State& state) {
  const std::string task = kTasks[state.range(0)];
  const int num_envs = 16, threads = int(state.range(1));
  state.SetLabel(task);
  const MujocoConfig c = mujoco_defaults(task);
  auto model = MujocoModel::load(mujoco_model_path(c), task);
  std::vector<std::unique_ptr<Env>> envs;
  for (int i = 0; i < num_envs; ++i) envs.push_back(MujocoEnv::create(model, c, i, 1));
  VectorEnv vec(std::move(envs), threads);
  std::vector<double> obs, actions(size_t(num_envs) * vec.action_space().size());
  std::vector<Info> infos;
  vec.reset(1, obs, infos);
  Rng rng(2);
  VectorStep out;
  for (auto _ : state) {
    for (double& a : actions) a = rng.uniform(-1, 1);
    vec.step(actions, out);
  }
  state.SetItemsProcessed(state.iterations() * num_envs);
}
BENCHMARK(BM_MujocoVectorStep)->ArgNames({"task", "threads"})->ArgsProduct({{0, 1, 2, 3, 4, 5}, {1, 2}})
    ->Unit(benchmark::kMicrosecond)->UseRealTime();

}  // namespace
}  // namespace sapps
