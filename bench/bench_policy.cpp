// The deployed policy runtime (deploy/policy.hpp): microseconds per deterministic action, one core,
// for the thesis's AO actor (H = 320, stack 7, 5×5 pixels, 9 actuators: 0.51 M multiply-adds, 2.0 MB of
// float32 weights) and the quadcopter's 64-64 MLP. Random weights: the time does not depend on them.
// BM_PolicyActAo times act() alone (the whole step); BM_PolicyActAoPrepared only act() after prepare().
// bench_learner's BM_ActorInferenceLibTorch times the same AO actor through LibTorch.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>

#include "core/rng.hpp"
#include "deploy/policy.hpp"

namespace {

using namespace sapps;

DenseLayer layer(LayerGroup g, int in, int out, Activation a, Rng& rng) {
  DenseLayer l;
  l.group = g, l.in = in, l.out = out, l.activation = a;
  for (int k = 0; k < in * out; ++k) l.weight.push_back(float(rng.normal() / std::sqrt(double(in))));
  l.bias.assign(size_t(out), 0.01f);
  return l;
}

PolicyModel ao_actor(int H) {
  Rng rng(1, 0);
  PolicyModel m;
  m.kind = PolicyKind::ao;
  m.obs_dim = 25, m.action_dim = 9, m.stack = 7, m.max_action = 10;
  m.obs_offset.assign(25, 0), m.obs_scale.assign(25, 1), m.action_low.assign(9, -10), m.action_high.assign(9, 10);
  const int F = 2 * H / 3;
  m.layers = {layer(LayerGroup::obs_head, 175, H, Activation::relu, rng), layer(LayerGroup::obs_head, H, H, Activation::relu, rng),
              layer(LayerGroup::act_head, 63, H, Activation::relu, rng),  layer(LayerGroup::act_head, H, H, Activation::relu, rng),
              layer(LayerGroup::combiner, 2 * H, F, Activation::relu, rng), layer(LayerGroup::combiner, F, F, Activation::relu, rng),
              layer(LayerGroup::combiner, F, F, Activation::relu, rng),   layer(LayerGroup::mean, F, 9, Activation::none, rng)};
  return m;
}

PolicyModel quadcopter_actor() {
  Rng rng(2, 0);
  PolicyModel m;
  m.obs_dim = 2, m.action_dim = 1;
  m.obs_offset.assign(2, 0), m.obs_scale.assign(2, 1), m.action_low = {-0.2f}, m.action_high = {0.2f};
  m.layers = {layer(LayerGroup::trunk, 2, 64, Activation::relu, rng), layer(LayerGroup::trunk, 64, 64, Activation::relu, rng),
              layer(LayerGroup::mean, 64, 1, Activation::none, rng)};
  return m;
}

// prepared: the decision latency when prepare() runs in the slack — prepare() is called between the
// actions, as in a loop, but only act() is timed (manual time).
void run(benchmark::State& state, const PolicyModel& m, bool prepared = false) {
  Policy p(m);
  Rng rng(3, 0);
  std::vector<double> obs(size_t(m.obs_dim) * 100), action(size_t(m.action_dim));
  for (double& x : obs) x = rng.normal();
  int k = 0;
  for (auto _ : state) {
    if (k % 100 == 0) p.reset();
    const double* o = obs.data() + size_t(k % 100) * size_t(m.obs_dim);
    if (prepared) {
      p.prepare();
      const auto t0 = std::chrono::steady_clock::now();
      p.act(o, action.data());
      state.SetIterationTime(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    } else {
      p.act(o, action.data());
    }
    benchmark::DoNotOptimize(action.data());
    ++k;
  }
  if (prepared) return;
  int64_t macs = 0;
  for (const DenseLayer& l : m.layers) macs += int64_t(l.in) * l.out;
  state.counters["GMAC/s"] = benchmark::Counter(double(macs), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_PolicyActAoPrepared(benchmark::State& state) { run(state, ao_actor(int(state.range(0))), true); }
BENCHMARK(BM_PolicyActAoPrepared)->Arg(320)->UseManualTime()->Unit(benchmark::kMicrosecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_PolicyActAo(benchmark::State& state) { run(state, ao_actor(int(state.range(0)))); }
BENCHMARK(BM_PolicyActAo)->Arg(320)->Arg(160)->Unit(benchmark::kMicrosecond)->Repetitions(5)->ReportAggregatesOnly(true);

// LipsNet-G on the same actor: the combiner's Jacobian norm in closed form (two F×F products, F = 213).
void BM_PolicyActAoLipsNet(benchmark::State& state) {
  PolicyModel m = ao_actor(320);
  m.lipsnet = LipsNetKind::global, m.lipsnet_eps = 1e-4f, m.lipsnet_k = 1.0f;
  run(state, m);
}
BENCHMARK(BM_PolicyActAoLipsNet)->Unit(benchmark::kMicrosecond)->Repetitions(3)->ReportAggregatesOnly(true);

void BM_PolicyActQuadcopter(benchmark::State& state) { run(state, quadcopter_actor()); }
BENCHMARK(BM_PolicyActQuadcopter)->Unit(benchmark::kMicrosecond)->Repetitions(5)->ReportAggregatesOnly(true);

}  // namespace
