// Speed of the WSL-AO env (acceptance figures of issue 2, recorded in BENCHMARKS.md).
#include <benchmark/benchmark.h>

#include "bench/clock_probe.hpp"
#include "bench/malloc_tuning.hpp"
#include <malloc.h>

#include <memory>

#include "control/shack_hartmann_controller.hpp"
#include "core/rng.hpp"
#include "envs/ao/ao_config_io.hpp"
#include "envs/ao/ao_env.hpp"

namespace sapps {
namespace {

AoConfig config(const std::string& preset, std::vector<std::string> sets) {
  return load_ao_config(preset, sets, SAPPS_CONFIG_DIR);
}

void run_steps(benchmark::State& state, const AoConfig& c) {
  auto system = std::make_shared<const AoSystem>(c);
  auto env = AoEnv::create(system, 0, 1);
  std::vector<double> obs, action(env->action_space().size());
  Info info;
  env->reset(1, obs, info);
  Rng rng(2);
  Transition t;
  for (int i = 0; i < 50; ++i) env->step(action, t);  // warm-up
  for (auto _ : state) {
    for (double& a : action) a = rng.uniform(-1, 1);
    env->step(action, t);
    if (t.truncated) env->reset(std::nullopt, obs, info);
  }
}

void BM_ThesisStep(benchmark::State& state) {
  const std::string precision = state.range(0) == 32 ? "float32" : "float64";
  const std::string velocity = std::to_string(state.range(1));
  run_steps(state, config("thesis", {"sim.precision=" + precision, "atmosphere.velocity=" + velocity}));
}
BENCHMARK(BM_ThesisStep)->ArgNames({"bits", "v"})->Args({32, 50})->Args({64, 50})->Args({32, 500})->Args({64, 500})
    ->Args({32, 5})->Unit(benchmark::kMicrosecond);

void BM_ThesisStepCubicShift(benchmark::State& state) {
  run_steps(state, config("thesis", {"sim.precision=float32", "atmosphere.shift_interpolation=cubic",
                                     "atmosphere.velocity=" + std::to_string(state.range(0))}));
}
BENCHMARK(BM_ThesisStepCubicShift)->ArgName("v")->Arg(50)->Arg(500)->Unit(benchmark::kMicrosecond);

void BM_PhysicalStep(benchmark::State& state) {
  run_steps(state, config("physical", {"atmosphere.velocity=" + std::to_string(state.range(0))}));
}
BENCHMARK(BM_PhysicalStep)->ArgName("v")->Arg(50)->Arg(500)->Unit(benchmark::kMicrosecond);

void BM_ShackHartmannStep(benchmark::State& state) {
  const AoConfig c = config("thesis", {"sim.precision=float32"});
  auto system = std::make_shared<const AoSystem>(c);
  auto env = AoEnv::create(system, 0, 1);
  ShackHartmannController sh(*system, 1);
  std::vector<double> obs;
  Info info;
  env->reset(1, obs, info);
  Transition t;
  for (int i = 0; i < 5; ++i) sh.step(*env, t);
  for (auto _ : state) sh.step(*env, t);  // 10 loop iterations + the env step
}
BENCHMARK(BM_ShackHartmannStep)->Unit(benchmark::kMicrosecond);

// A user's first env, ready to step: a new system, the env, and its first (seeded) reset, which
// draws the first screen and builds the shared extrusion model. No Shack-Hartmann.
void BM_ConstructEnvAndReset(benchmark::State& state) {
  const AoConfig c = config("thesis", {"sim.precision=float32"});
  for (auto _ : state) {
    auto system = std::make_shared<const AoSystem>(c);
    auto env = AoEnv::create(system, 0, 1);
    std::vector<double> obs;
    Info info;
    env->reset(1, obs, info);
    benchmark::DoNotOptimize(obs.data());
  }
}
BENCHMARK(BM_ConstructEnvAndReset)->Unit(benchmark::kMillisecond)->Iterations(5);

// Each extra env of a vector env over one shared system: construction alone (range 0) or
// construction and its first seeded reset (range 1, which allocates and draws its screen); time
// and heap bytes per env.
void BM_ExtraEnvOfVectorEnv(benchmark::State& state) {
  const AoConfig c = config("thesis", {"sim.precision=float32"});
  auto system = std::make_shared<const AoSystem>(c);
  std::vector<std::unique_ptr<AoEnv>> envs;
  envs.push_back(AoEnv::create(system, 0, 1));
  std::vector<double> obs;
  Info info;
  envs.back()->reset(1, obs, info);
  const size_t before = mallinfo2().uordblks + mallinfo2().hblkhd;
  int index = 1;
  for (auto _ : state) {
    envs.push_back(AoEnv::create(system, index++, 1));
    if (state.range(0)) envs.back()->reset(1, obs, info);
  }
  const size_t after = mallinfo2().uordblks + mallinfo2().hblkhd;
  state.counters["MB_per_env"] = double(after - before) / double(index - 1) / 1e6;
}
BENCHMARK(BM_ExtraEnvOfVectorEnv)->ArgName("with_reset")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond)->Iterations(50);


}  // namespace
}  // namespace sapps
