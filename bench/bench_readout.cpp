// The fused per-step optics kernel (phase, exp(iφ), fibre overlaps, detector samples) at 240².
#include <benchmark/benchmark.h>

#include "bench/malloc_tuning.hpp"

#include <cmath>

#include "core/rng.hpp"
#include "optics/aperture.hpp"
#include "optics/fiber_modes.hpp"
#include "optics/modal_dm.hpp"
#include "optics/pupil_readout.hpp"

namespace sapps {

template <typename Real>
static void BM_PupilReadout(benchmark::State& state) {
  const int n = int(state.range(0));
  const Grid pupil = Grid::symmetric(n, 0.5), focal = Grid::symmetric(128, 52.5e-6);
  ReadoutSpec s;
  s.pupil = pupil;
  s.aperture = circular_aperture(pupil, 0.5);
  s.amplitude = 1;
  s.wavelength = 1.5e-6;
  s.focal_length = 0.5 / 0.28;
  s.focal = focal;
  for (auto& m : step_index_fiber_modes(focal, 9e-6, 0.14, 1.5e-6)) s.focal_functions.push_back(m.field);
  s.sample_x = s.sample_y = Grid::symmetric(5, 52.5e-6).coords();
  s.polynomial_radius = 0.25;
  PupilReadout<Real> readout(s);
  Rng rng(1);
  std::vector<Real> screen(pupil.size());
  for (auto& v : screen) v = Real(3 * rng.normal());
  std::vector<double> poly(16);
  for (auto& v : poly) v = 0.1 * rng.normal();
  ReadoutResult out;
  for (auto _ : state) {
    readout.evaluate(screen.data(), nullptr, poly.data(), out);
    benchmark::DoNotOptimize(out.samples.data());
  }
}
BENCHMARK_TEMPLATE(BM_PupilReadout, float)->Arg(240)->Arg(128)->Unit(benchmark::kMicrosecond);
BENCHMARK_TEMPLATE(BM_PupilReadout, double)->Arg(240)->Arg(128)->Unit(benchmark::kMicrosecond);

}  // namespace sapps
