// The Shack–Hartmann baseline against the reference (HCIPy 0.6.0, tests/data/ao-reference/
// shack_hartmann.json): with shack_hartmann.optics = "reference" (the whole pupil through the lenslet
// array and one Fresnel FFT propagation) the calibration, every iteration of the noiseless 10-
// iteration loop and the coupling it reaches match per screen; the per-lenslet model stays an option
// and is measurably off.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "control/shack_hartmann_controller.hpp"
#include "core/npy.hpp"
#include "envs/ao/ao_config_io.hpp"
#include "envs/ao/ao_env.hpp"
#include "optics/shack_hartmann.hpp"

namespace sapps {
namespace {

std::string data(const std::string& name) { return std::string(SAPPS_TEST_DATA) + "/ao-reference/" + name; }

nlohmann::json fixture() {
  std::ifstream in(data("shack_hartmann.json"));
  return nlohmann::json::parse(in);
}

// Largest |a − b| relative to the largest |b|: for vectors whose small entries are noise-level.
double rel_max(const std::vector<double>& a, const std::vector<double>& b) {
  double diff = 0, scale = 0;
  for (size_t i = 0; i < b.size(); ++i) diff = std::max(diff, std::fabs(a[i] - b[i])), scale = std::max(scale, std::fabs(b[i]));
  return diff / scale;
}

AoConfig thesis_on(const std::string& screen, const std::string& optics) {
  return load_ao_config("thesis",
                        {"atmosphere.mode=quasi_static", "atmosphere.screen_file=" + data(screen), "sim.precision=float64",
                         "shack_hartmann.photon_noise=false", "shack_hartmann.optics=" + optics},
                        SAPPS_CONFIG_DIR);
}

TEST(ShackHartmannReference, TheThesisPresetUsesTheReferenceOptics) {
  EXPECT_EQ(load_ao_config("thesis", {}, SAPPS_CONFIG_DIR).shack_hartmann.optics, "reference");
  EXPECT_EQ(AoConfig{}.shack_hartmann.optics, "reference");
}

TEST(ShackHartmannReference, CalibrationMatches) {
  const AoSystem system(thesis_on("screen_sh_101.npy", "reference"));
  const ShackHartmannSensor& sh = system.shack_hartmann();
  ASSERT_EQ(sh.num_valid(), 109);
  const NpyArray ref = load_npy(data("sh_slopes_ref.npy"));  // (2, 109): x row, y row
  ASSERT_EQ(ref.shape, (std::vector<int64_t>{2, 109}));
  EXPECT_LT(rel_max(sh.reference_slopes(), ref.data), 1e-10);
  const NpyArray r = load_npy(data("sh_reconstruction_matrix.npy"));  // (10, 218)
  ASSERT_EQ(r.shape, (std::vector<int64_t>{10, 218}));
  const std::vector<double>& mine = system.shack_hartmann_reconstructor();
  // Row by row (the piston row is ~0 in both): each mode's reconstructor to 1e-9 of its own scale.
  for (int j = 1; j < 10; ++j) {
    const std::vector<double> a(mine.begin() + j * 218, mine.begin() + (j + 1) * 218);
    const std::vector<double> b(r.data.begin() + j * 218, r.data.begin() + (j + 1) * 218);
    EXPECT_LT(rel_max(a, b), 1e-9) << "mode " << j;
  }
}

// Per screen: the SH mirror before each of the 10 iterations and at the end, and the coupling the
// env reaches with it.
void run_loop(const nlohmann::json& screen, const std::string& optics, double actuator_tol, double coupling_tol,
              double* coupling_error = nullptr) {
  const auto& sh10 = screen["shack_hartmann_noiseless_10it"];
  auto system = std::make_shared<const AoSystem>(thesis_on(screen["file"], optics));
  auto env = AoEnv::create(system, 0, 1);
  std::vector<double> obs;
  Info info;
  env->reset(1, obs, info);
  ShackHartmannController sh(*system, 1);
  sh.reset(*env);
  Transition t;
  const auto& before = sh10["sh_actuators_before_each_iteration_m"];
  for (size_t it = 0; it < before.size(); ++it) {
    // Modes 1..9 (piston's command is ~1e-15 in both).
    const std::vector<double> want = before[it].get<std::vector<double>>();
    if (it > 0) {
      EXPECT_LT(rel_max(std::vector<double>(sh.commands().begin() + 1, sh.commands().end()),
                        std::vector<double>(want.begin() + 1, want.end())),
                actuator_tol)
          << "before iteration " << it;
    }
    sh.converge(*env, 1, t);
  }
  const std::vector<double> final_m = sh10["sh_actuators_final_m"].get<std::vector<double>>();
  EXPECT_LT(rel_max(std::vector<double>(sh.commands().begin() + 1, sh.commands().end()),
                    std::vector<double>(final_m.begin() + 1, final_m.end())),
            actuator_tol);
  // The baseline's own step from a flat SH mirror: 10 iterations, then the env's step with them.
  ShackHartmannController fresh(*system, 1);
  fresh.reset(*env);
  fresh.step(*env, t);
  const double want = sh10["coupling"], got = t.info.get("coupling");
  const double err = std::fabs(got - want) / want;
  if (coupling_error) *coupling_error = err;
  EXPECT_LT(err, coupling_tol) << "coupling " << got << " vs " << want;
}

TEST(ShackHartmannReference, NoiselessLoopMatchesPerScreen) {
  const auto f = fixture();
  ASSERT_EQ(f["screens"].size(), 3u);
  for (const auto& s : f["screens"]) {
    SCOPED_TRACE(s["file"].get<std::string>());
    double err = 0;
    run_loop(s, "reference", 1e-9, 1e-9, &err);
    std::cout << s["file"].get<std::string>() << ": coupling relative error " << err << "\n";
  }
}

// The per-lenslet model drops the light that spills between cells: its loop lands near, not on, the
// reference's (about half a percent of coupling per screen), which is why it is not the default.
TEST(ShackHartmannReference, PerLensletModelIsAnApproximation) {
  const auto f = fixture();
  double worst = 0;
  for (const auto& s : f["screens"]) {
    double err = 0;
    run_loop(s, "per_lenslet", 0.5, 0.05, &err);
    std::cout << s["file"].get<std::string>() << ": per-lenslet coupling relative error " << err << "\n";
    worst = std::max(worst, err);
  }
  EXPECT_GT(worst, 1e-4);
}

}  // namespace
}  // namespace sapps
