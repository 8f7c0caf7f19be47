// 200 independent static screens per r0, against the reference's 200-screen statistics (A§15.3).
// Means must agree within 2 combined standard errors sqrt(SE_port² + SE_ref²) for the flat-mirror and
// Shack-Hartmann couplings (the acceptance); the phase variances and detector figures within 3.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "control/baseline.hpp"
#include "control/shack_hartmann_controller.hpp"
#include "envs/ao/ao_config_io.hpp"
#include "envs/ao/ao_env.hpp"

namespace sapps {
namespace {

struct Study {
  std::vector<double> flat, sh10, sh30, var_piston, var_tt, centre, sum;
};

double tt_removed_variance(const std::vector<double>& phase, const AoSystem& sys) {
  // Least-squares fit of 1, x, y over the aperture, then the residual's variance.
  const Grid& g = sys.pupil();
  double n = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0, s = 0, spx = 0, spy = 0, spp = 0;
  for (int iy = 0; iy < g.n; ++iy)
    for (int ix = 0; ix < g.n; ++ix) {
      const int p = iy * g.n + ix;
      if (sys.aperture()[p] == 0) continue;
      const double x = g.coord(ix), y = g.coord(iy), v = phase[p];
      n += 1, sx += x, sy += y, sxx += x * x, syy += y * y, sxy += x * y;
      s += v, spx += v * x, spy += v * y, spp += v * v;
    }
  // Symmetric aperture: the normal equations decouple (Σx = Σy = Σxy = 0 to rounding).
  const double mean = s / n, bx = spx / sxx, by = spy / syy;
  return spp / n - mean * mean - bx * spx / n - by * spy / n;
}

Study run_study(double r0, int screens) {
  const AoConfig c = load_ao_config("thesis", {"atmosphere.mode=quasi_static", "atmosphere.r0=" + std::to_string(r0),
                                               "sim.precision=float32"},
                                    SAPPS_CONFIG_DIR);
  auto system = std::make_shared<const AoSystem>(c);
  auto env = AoEnv::create(system, 0, 2024);
  ShackHartmannController sh(*system, 2024);
  Study st;
  Transition t;
  std::vector<double> phase;
  for (int s = 0; s < screens; ++s) {
    if (s > 0) env->new_screen();
    env->measure_now(nullptr, t);
    st.flat.push_back(t.info.get("coupling"));
    st.centre.push_back(env->last_measurement().obs[12]);
    double total = 0;
    for (double v : env->last_measurement().obs) total += v;
    st.sum.push_back(total);
    env->screen_phase(phase);
    double m = 0, m2 = 0;
    int n = 0;
    for (size_t p = 0; p < phase.size(); ++p)
      if (system->aperture()[p] != 0) m += phase[p], m2 += phase[p] * phase[p], ++n;
    st.var_piston.push_back(m2 / n - (m / n) * (m / n));
    st.var_tt.push_back(tt_removed_variance(phase, *system));
    sh.reset(*env);
    sh.converge(*env, 10, t);
    st.sh10.push_back(t.info.get("coupling"));
    sh.converge(*env, 20, t);  // cumulative: 30 iterations
    st.sh30.push_back(t.info.get("coupling"));
  }
  return st;
}

void compare(const std::vector<double>& values, const nlohmann::json& ref, double max_se, const std::string& what) {
  const SampleStatistics s = describe(values);
  const double se_ref = ref["standard_error_of_mean"], combined = std::hypot(s.standard_error, se_ref);
  const double z = (s.mean - ref["mean"].get<double>()) / combined;
  std::printf("%-34s port %.4f ± %.4f (std %.4f)  reference %.4f ± %.4f (std %.4f)  z = %+.2f\n", what.c_str(), s.mean,
              s.standard_error, s.std, ref["mean"].get<double>(), se_ref, ref["std"].get<double>(), z);
  EXPECT_LT(std::fabs(z), max_se) << what;
}

void check(double r0, const std::string& key) {
  std::ifstream in(std::string(SAPPS_TEST_DATA) + "/ao-reference/statistics.json");
  const auto ref = nlohmann::json::parse(in)["statistics"][key];
  const Study st = run_study(r0, 200);
  compare(st.flat, ref["flat_coupling"], 2.0, key + " flat coupling");
  compare(st.sh10, ref["sh_closed_loop_10it"], 2.0, key + " SH 10 iterations");
  compare(st.sh30, ref["sh_closed_loop_30it"], 2.0, key + " SH 30 iterations");
  compare(st.var_piston, ref["phase_var_piston_removed_rad2_at_1p5um"], 3.0, key + " piston-removed variance");
  compare(st.var_tt, ref["phase_var_tt_removed_rad2_at_1p5um"], 3.0, key + " tip/tilt-removed variance");
  compare(st.centre, ref["obs_center_pixel_flat"], 3.0, key + " centre sample, flat");
  compare(st.sum, ref["obs_sum_flat"], 3.0, key + " sum of samples, flat");
}

TEST(ReferenceStatistics, WeakTurbulenceR0_025) { check(0.25, "r0_0.25"); }
TEST(ReferenceStatistics, StrongTurbulenceR0_010) { check(0.10, "r0_0.10"); }

}  // namespace
}  // namespace sapps
