// Phase screens at the thesis size (240² over 0.5 m, L0 = 10 m, r0 = 0.0632 m at 1.5 µm):
// building the shared model/generator, static screens, a new screen with its first reset, one
// extruded column, the sub-pixel shift, and whole env steps at 5 / 50 / 500 m/s with Δt = 1e-4 s
// (0.24 / 2.4 / 24 px per step).
// No mallopt(): the screens allocate their large buffers themselves (LargeBuffer, huge pages) and
// keep no Eigen product's packing on the heap, so no figure here depends on glibc's thresholds.
// The machine's clock and co-tenants move these figures by up to 2x: compare runs made at the
// same time (alternating binaries), and note the load.
#include <benchmark/benchmark.h>

#include <memory>
#include <vector>

#include "optics/infinite_screen.hpp"
#include "optics/static_screen.hpp"

namespace sapps {
namespace {

constexpr double kL0 = 10.0, kR0 = 0.0631542;
const Grid kGrid = Grid::symmetric(240, 0.5);

const StaticScreenGenerator& generator() {
  static const StaticScreenGenerator g(kGrid, kL0);
  return g;
}
const InfiniteScreenModel& model() {
  static const InfiniteScreenModel m(kGrid, kL0, 0);
  return m;
}

void BM_ModelBuild(benchmark::State& state) {
  for (auto _ : state) {
    InfiniteScreenModel m(kGrid, kL0, 0);
    benchmark::DoNotOptimize(m.A().data());
  }
}
BENCHMARK(BM_ModelBuild)->Unit(benchmark::kMillisecond)->Iterations(5);

void BM_GeneratorBuild(benchmark::State& state) {
  for (auto _ : state) {
    StaticScreenGenerator g(kGrid, kL0);
    benchmark::DoNotOptimize(&g);
  }
}
BENCHMARK(BM_GeneratorBuild)->Unit(benchmark::kMillisecond)->Iterations(5);

template <class Real>
void BM_StaticScreen(benchmark::State& state) {
  std::vector<Real> a(kGrid.size());
  Rng rng(1);
  for (auto _ : state) {
    generator().generate(rng, kR0, a.data());
    benchmark::DoNotOptimize(a.data());
  }
}
BENCHMARK(BM_StaticScreen<double>)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StaticScreen<float>)->Unit(benchmark::kMillisecond);

template <class Real>
void BM_StaticScreenPair(benchmark::State& state) {
  std::vector<Real> a(kGrid.size()), b(kGrid.size());
  Rng rng(1);
  for (auto _ : state) {
    generator().generate_pair(rng, kR0, a.data(), b.data());
    benchmark::DoNotOptimize(a.data());
  }
  state.counters["per_screen_ms"] = benchmark::Counter(2 * state.iterations(), benchmark::Counter::kIsRate |
                                                                                    benchmark::Counter::kInvert);
}
BENCHMARK(BM_StaticScreenPair<double>)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StaticScreenPair<float>)->Unit(benchmark::kMillisecond);

// An extra env's screen: a new InfiniteScreen and its first reset (allocates its state and draws
// the initial screen), kept alive as a vector env keeps its envs. The first touch of fresh memory
// is part of the figure (on this project's VMs: ~0.1 ms per 2 MiB huge page of recycled memory,
// several ms for memory the guest has not used since boot).
template <class Real>
void BM_NewScreenAndReset(benchmark::State& state) {
  std::vector<std::unique_ptr<InfiniteScreen<Real>>> screens;
  Rng rng(5);
  (void)model(), (void)generator();  // built outside the timing
  {
    InfiniteScreen<Real> warm(model(), generator(), kR0);
    warm.reset(rng);  // the generator's per-thread scratch
  }
  for (auto _ : state) {
    screens.push_back(std::make_unique<InfiniteScreen<Real>>(model(), generator(), kR0));
    screens.back()->reset(rng);
    benchmark::DoNotOptimize(screens.back()->phase());
  }
}
BENCHMARK(BM_NewScreenAndReset<float>)->Unit(benchmark::kMicrosecond)->Iterations(50);
BENCHMARK(BM_NewScreenAndReset<double>)->Unit(benchmark::kMicrosecond)->Iterations(50);

// One extruded column: advance by exactly δ (the phase itself is not requested).
template <class Real>
void BM_ExtrudeColumn(benchmark::State& state) {
  InfiniteScreen<Real> s(model(), generator(), kR0);
  Rng rng(2);
  s.reset(rng);
  for (auto _ : state) s.advance(kGrid.delta, rng);
  benchmark::DoNotOptimize(s.phase());
}
BENCHMARK(BM_ExtrudeColumn<float>)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ExtrudeColumn<double>)->Unit(benchmark::kMicrosecond);

// The sub-pixel shift of an unchanged stored screen (spline5: prefilter cached, evaluation only).
template <class Real>
void BM_Shift(benchmark::State& state) {
  const auto mode = ShiftInterpolation(state.range(0));
  InfiniteScreen<Real> s(model(), generator(), kR0, mode);
  Rng rng(3);
  s.reset(rng);
  s.advance(0.37 * kGrid.delta, rng);
  std::vector<Real> out(kGrid.size());
  for (auto _ : state) {
    s.compute_phase(out.data());
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_Shift<float>)->ArgName("mode(0=spline5,1=cubic,2=linear)")->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Shift<double>)->ArgName("mode(0=spline5,1=cubic,2=linear)")->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);

// A whole env step of the screen: set_time(t + Δt) at the wind speed, then phase().
template <class Real>
void BM_Step(benchmark::State& state) {
  const auto mode = ShiftInterpolation(state.range(0));
  const double velocity = double(state.range(1));
  InfiniteScreen<Real> s(model(), generator(), kR0, mode);
  Rng rng(4);
  s.reset(rng);
  double t = 0;
  for (auto _ : state) {
    t += 1e-4;
    s.set_time(t, velocity, rng);
    benchmark::DoNotOptimize(s.phase());
  }
  state.counters["columns_per_step"] = double(s.extruded_columns()) / double(state.iterations());
}
BENCHMARK(BM_Step<float>)
    ->ArgNames({"mode", "v"})
    ->ArgsProduct({{0, 1, 2}, {5, 50, 500}})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Step<double>)->ArgNames({"mode", "v"})->ArgsProduct({{0, 2}, {50}})->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace sapps
