// Shack–Hartmann sensor timings at the thesis setup (240² pupil, 12 lenslets, 109 valid) and
// at 128²: construction, one measurement (float64 / float32, full grid / packed, with and
// without photon noise), calibration, and the 10-iteration integrator of one env step.
#include <benchmark/benchmark.h>

#include <Eigen/Dense>
#include <algorithm>
#include <vector>

#include "optics/aperture.hpp"
#include "optics/shack_hartmann.hpp"
#include "optics/tikhonov.hpp"
#include "optics/zernike.hpp"

namespace {

using namespace sapps;

struct Fixture {
  Grid grid;
  std::vector<double> aperture;
  ShackHartmannSensor sensor;
  std::vector<std::vector<double>> modes;  // ptp-normalised Noll 1..10 (A§5.1)
  std::vector<double> phase;               // an aberration of a few radians
  explicit Fixture(int n)
      : grid(Grid::symmetric(n, 0.5)), aperture(circular_aperture(grid, 0.5)), sensor(grid, aperture), modes(zernike_basis(grid, 10, 0.5)) {
    for (auto& m : modes) {
      const auto [lo, hi] = std::minmax_element(m.begin(), m.end());
      const double ptp = *hi - *lo;
      for (double& v : m) v /= ptp;
    }
    Rng rng(1);
    phase.assign(grid.size(), 0.0);
    for (int j = 1; j < 10; ++j) {
      const double c = rng.uniform(-3, 3);
      for (int i = 0; i < grid.size(); ++i) phase[i] += c * modes[j][i];
    }
  }
};

const Fixture& fixture(int n) {
  static const Fixture f240(240), f128(128);
  return n == 240 ? f240 : f128;
}

void BM_Construct(benchmark::State& state) {
  const Grid g = Grid::symmetric(int(state.range(0)), 0.5);
  const auto ap = circular_aperture(g, 0.5);
  for (auto _ : state) {
    ShackHartmannSensor sh(g, ap);
    benchmark::DoNotOptimize(sh.num_valid());
  }
}
BENCHMARK(BM_Construct)->Arg(240)->Arg(128)->Unit(benchmark::kMillisecond);

// range(0): grid; range(1): 0 float64, 1 float32; range(2): photon noise.
void BM_Measure(benchmark::State& state) {
  const Fixture& f = fixture(int(state.range(0)));
  const bool single = state.range(1), noisy = state.range(2);
  std::vector<float> phase_f(f.phase.begin(), f.phase.end());
  std::vector<double> slopes(f.sensor.num_slopes());
  Rng rng(3);
  for (auto _ : state) {
    if (single) f.sensor.measure(phase_f.data(), noisy ? &rng : nullptr, slopes.data(), 1e-4);
    else f.sensor.measure(f.phase.data(), noisy ? &rng : nullptr, slopes.data(), 1e-4);
    benchmark::DoNotOptimize(slopes.data());
  }
}
BENCHMARK(BM_Measure)
    ->ArgNames({"n", "float", "noise"})
    ->ArgsProduct({{240, 128}, {0, 1}, {0, 1}})
    ->Unit(benchmark::kMicrosecond);

void BM_MeasurePackedFloat(benchmark::State& state) {
  const Fixture& f = fixture(int(state.range(0)));
  const bool noisy = state.range(1);
  std::vector<float> packed(f.sensor.packed_size());
  f.sensor.pack(f.phase.data(), packed.data());
  std::vector<double> slopes(f.sensor.num_slopes());
  Rng rng(3);
  const double photons = f.sensor.photon_flux() * 1e-4;
  for (auto _ : state) {
    f.sensor.measure_packed(packed.data(), noisy ? &rng : nullptr, slopes.data(), photons);
    benchmark::DoNotOptimize(slopes.data());
  }
}
BENCHMARK(BM_MeasurePackedFloat)->ArgNames({"n", "noise"})->ArgsProduct({{240, 128}, {0, 1}})->Unit(benchmark::kMicrosecond);

// Calibration as at env construction: 10 modes × 2 probes, float64, then the Tikhonov inverse.
void BM_Calibrate(benchmark::State& state) {
  const Fixture& f = fixture(int(state.range(0)));
  for (auto _ : state) {
    const Eigen::MatrixXd im = interaction_matrix(f.sensor, f.modes, CalibrationConvention::reference);
    const Eigen::MatrixXd r = tikhonov_inverse(im, 1e-3);
    benchmark::DoNotOptimize(r.data());
  }
}
BENCHMARK(BM_Calibrate)->Arg(240)->Arg(128)->Unit(benchmark::kMillisecond);

// The SH part of one env step (A§10.4) on the fast path: 10 × (packed phase = frozen
// atmosphere + DM modes · 2k·a, in float; noisy measure; a ← 0.99 a − 0.3 R s).
void BM_EnvStepLoopPackedFloat(benchmark::State& state) {
  const Fixture& f = fixture(int(state.range(0)));
  const ShackHartmannSensor& sh = f.sensor;
  const int np = sh.packed_size(), nm = 10;
  const double k2 = 2 * 6.283185307179586 / sh.params().wavelength;
  Eigen::MatrixXf modes_packed(np, nm);  // mode surfaces at the packed pixels, × 2k
  for (int j = 0; j < nm; ++j)
    for (int i = 0; i < np; ++i) modes_packed(i, j) = float(k2 * f.modes[j][sh.packed_pixels()[i]]);
  Eigen::VectorXf atm(np), phase(np);
  sh.pack(f.phase.data(), atm.data());
  const Eigen::MatrixXd R = tikhonov_inverse(interaction_matrix(sh, f.modes, CalibrationConvention::reference), 1e-3);
  Eigen::VectorXd a = Eigen::VectorXd::Zero(nm), s(sh.num_slopes());
  Rng rng(9);
  const double photons = sh.photon_flux() * 1e-4;
  for (auto _ : state) {
    for (int it = 0; it < 10; ++it) {
      phase.noalias() = atm + modes_packed * a.cast<float>();
      sh.measure_packed(phase.data(), &rng, s.data(), photons);
      a = 0.99 * a - 0.3 * (R * s);
    }
    benchmark::DoNotOptimize(a.data());
  }
}
BENCHMARK(BM_EnvStepLoopPackedFloat)->Arg(240)->Arg(128)->Unit(benchmark::kMicrosecond);

}  // namespace
