#include "control/baseline.hpp"

#include <algorithm>
#include <cmath>

#include "control/controller.hpp"
#include "core/error.hpp"
#include "envs/ao/ao_env.hpp"

namespace sapps {

double percentile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return NAN;
  const double pos = q * double(sorted.size() - 1);
  const size_t lo = size_t(std::floor(pos)), hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (pos - double(lo)) * (sorted[hi] - sorted[lo]);
}

SampleStatistics describe(std::vector<double> v) {
  SampleStatistics s;
  s.n = int(v.size());
  if (v.empty()) return s;
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / s.n;
  double ss = 0;
  for (double x : v) ss += (x - s.mean) * (x - s.mean);
  s.std = std::sqrt(ss / s.n);
  s.standard_error = s.std / std::sqrt(double(s.n));
  std::sort(v.begin(), v.end());
  s.p10 = percentile(v, 0.10);
  s.p50 = percentile(v, 0.50);
  s.p90 = percentile(v, 0.90);
  return s;
}

BaselineResult run_baseline(const AoSystem& system, const std::string& name, int screens, uint64_t seed, int iterations) {
  if (screens < 1) throw ConfigError("screens", "must be >= 1, got " + std::to_string(screens));
  if (!system.config().atmosphere.enabled) throw ConfigError("atmosphere.enabled", "a baseline needs the atmosphere");
  std::shared_ptr<const AoSystem> shared(&system, [](const AoSystem*) {});  // non-owning
  auto env = AoEnv::create(shared, 0, seed);
  auto controller = make_controller(name, system, seed);
  if (iterations <= 0)
    iterations = name == "spgd" ? system.config().spgd.iterations : system.config().shack_hartmann.iterations;
  BaselineResult result;
  Transition t;
  for (int s = 0; s < screens; ++s) {
    if (s > 0) env->new_screen();
    controller->reset(*env);
    controller->converge(*env, iterations, t);
    result.couplings.push_back(t.info.get("coupling"));
  }
  result.coupling = describe(result.couplings);
  return result;
}

}  // namespace sapps
