#pragma once
// Coupling statistics of a controller over independent static screens (the reference's 200-screen
// study, A§15.3): each screen is frozen, the controller starts from a flat mirror and iterates,
// then the coupling is measured.
#include <string>
#include <vector>

#include "envs/ao/ao_system.hpp"

namespace sapps {

struct SampleStatistics {
  double mean = 0, std = 0, p10 = 0, p50 = 0, p90 = 0, standard_error = 0;
  int n = 0;
};
// Population std and numpy's linear-interpolation percentiles.
SampleStatistics describe(std::vector<double> values);
double percentile(const std::vector<double>& sorted, double q);

struct BaselineResult {
  SampleStatistics coupling;
  std::vector<double> couplings;
};

// iterations: controller loop iterations per screen (SH, SPGD); <= 0 uses the config's per-step count.
// With atmosphere.screen_file set, every screen is that file's. Screens are drawn from (seed, 0).
BaselineResult run_baseline(const AoSystem& system, const std::string& controller, int screens, uint64_t seed,
                            int iterations);

}  // namespace sapps
