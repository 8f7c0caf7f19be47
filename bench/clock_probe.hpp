#pragma once
// BM_ClockProbe, registered by every bench program that includes this: the core clock while
// benchmarking. A chain of dependent integer adds runs at one add per cycle, so adds per second =
// cycles per second. This VM's clock moves between ~2.1 and ~3.3 GHz with its neighbours' load;
// read the other figures of the same run next to this one.
#include <benchmark/benchmark.h>

#include <cstdint>

namespace sapps::bench {

inline void BM_ClockProbe(benchmark::State& state) {
  constexpr int64_t kAdds = 1 << 22;
  for (auto _ : state) {
    int64_t x = 0;
    for (int64_t i = 0; i < kAdds; ++i) {
      x += i;
      asm volatile("" : "+r"(x));  // keeps the chain: one dependent add per iteration
    }
    benchmark::DoNotOptimize(x);
  }
  state.counters["GHz"] = benchmark::Counter(double(kAdds) * double(state.iterations()) / 1e9, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ClockProbe)->Unit(benchmark::kMillisecond);

}  // namespace sapps::bench
