// The thesis preset through the env's own step() against the reference fixtures (HCIPy 0.6.0).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/float16.hpp"
#include "core/npy.hpp"
#include "envs/ao/ao_config_io.hpp"
#include "envs/ao/ao_env.hpp"

namespace sapps {
namespace {

nlohmann::json fixture(const std::string& name) {
  std::ifstream in(std::string(SAPPS_TEST_DATA) + "/ao-reference/" + name);
  return nlohmann::json::parse(in);
}

double rel(double a, double b) { return std::fabs(a - b) / std::max(std::fabs(b), 1e-300); }

AoConfig thesis(const std::vector<std::string>& sets) { return load_ao_config("thesis", sets, SAPPS_CONFIG_DIR); }

// One case: obs (float64 and the returned quantised obs), coupling, tilt, reward, surface std.
void expect_case(const nlohmann::json& c, const Transition& t, const AoEnv& env, double tol, bool exact_float16) {
  const auto& obs64 = env.last_measurement().obs;
  for (int i = 0; i < 25; ++i) {
    EXPECT_LT(rel(obs64[i], c["obs_float64"][i]), tol) << "obs_float64[" << i << "]";
    if (exact_float16) {
      EXPECT_EQ(t.obs[i], c["obs_float16"][i].get<double>()) << "obs_float16[" << i << "]";
    }
  }
  EXPECT_LT(rel(t.info.get("coupling"), c["coupling"]), tol);
  const double tilt = c["tilt_error"];
  if (std::fabs(tilt) < 1e-12) EXPECT_LT(std::fabs(t.info.get("tilt_error")), 1e-12);
  else EXPECT_LT(rel(t.info.get("tilt_error"), tilt), tol);
  EXPECT_LT(rel(t.reward, c["reward"]), tol);
  const double std_ref = c["surface_std_full_grid"];
  if (std_ref == 0) EXPECT_EQ(t.info.get("dm_surface_std"), 0.0);
  else EXPECT_LT(rel(t.info.get("dm_surface_std"), std_ref), tol);
}

void run_vectors(const std::string& precision, double tol) {
  const auto v = fixture("vectors.json");
  auto system = std::make_shared<const AoSystem>(thesis({"atmosphere.enabled=false", "sim.precision=" + precision}));
  auto env = AoEnv::create(system, 0, 1);
  for (const auto& c : v["vectors"]) {
    std::vector<double> obs;
    Info info;
    env->reset(1, obs, info);
    Transition t;
    env->step(c["action_exact"].get<std::vector<double>>(), t);
    expect_case(c, t, *env, tol, precision == "float64");
    for (int i = 0; i < 10; ++i) {
      const double a = c["actuators"][i];
      if (a == 0) EXPECT_EQ(env->actuators()[i], 0.0);
      else EXPECT_LT(rel(env->actuators()[i], a), tol);
    }
  }
}

void run_screens(const std::string& precision, double tol) {
  const auto v = fixture("screens.json");
  for (const auto& sc : v["screens"]) {
    const std::string file = std::string(SAPPS_TEST_DATA) + "/ao-reference/" + sc["file"].get<std::string>();
    auto system = std::make_shared<const AoSystem>(
        thesis({"atmosphere.mode=quasi_static", "atmosphere.screen_file=" + file, "sim.precision=" + precision}));
    auto env = AoEnv::create(system, 0, 1);
    std::vector<double> obs;
    Info info;
    env->reset(1, obs, info);
    for (const auto& c : sc["cases"]) {
      Transition t;
      if (c["label"] == "flat_mirror") env->step_flat(t);
      else env->step(c["action_exact"].get<std::vector<double>>(), t);
      SCOPED_TRACE(sc["file"].get<std::string>() + " " + c["label"].get<std::string>());
      expect_case(c, t, *env, tol, precision == "float64");
    }
  }
}

TEST(AoEnvReference, DeterministicVectorsFloat64) { run_vectors("float64", 1e-9); }
TEST(AoEnvReference, DeterministicVectorsFloat32) { run_vectors("float32", 1e-4); }
TEST(AoEnvReference, FixedScreensFloat64) { run_screens("float64", 1e-9); }
TEST(AoEnvReference, FixedScreensFloat32) { run_screens("float32", 1e-4); }

TEST(AoEnvReference, UnaberratedConstants) {
  const auto v = fixture("vectors.json");
  const AoSystem system(thesis({"atmosphere.enabled=false"}));
  EXPECT_LT(rel(system.unaberrated_coupling(), v["constants"]["unaberrated_coupling_core_9.0um"]), 1e-9);
  EXPECT_LT(rel(system.unaberrated_obs()[12], v["constants"]["unaberrated_obs_center"]), 1e-9);
  const AoSystem old_fibre(thesis({"atmosphere.enabled=false", "fiber.core_radius=4.5e-6"}));
  EXPECT_LT(rel(old_fibre.unaberrated_coupling(), v["constants"]["unaberrated_coupling_core_4.5um"]), 1e-9);
}

TEST(AoEnvPhysical, TrueSingleModeFibreCouplingLimit) {
  // An unaberrated circular pupil into a matched Gaussian mode: 2[(1 − e^{−β²})/β]² = 0.8145 at β = 1.1209.
  const AoSystem system(load_ao_config("physical", {"atmosphere.enabled=false"}, SAPPS_CONFIG_DIR));
  EXPECT_NEAR(system.unaberrated_coupling(), 0.8145, 0.002);
}

}  // namespace
}  // namespace sapps
