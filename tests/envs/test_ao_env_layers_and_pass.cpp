// The AO env beyond the reference's one frozen layer: several layers (atmosphere.layers, a Bufton
// wind profile) and a LEO pass (atmosphere.mode = pass). One layer through the layered path is the
// reference's screen; a pass's episodes fly its windows, r0 following the zenith angle; a low
// window couples less light than the zenith one.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/error.hpp"
#include "envs/ao/ao_config_io.hpp"
#include "envs/ao/ao_env.hpp"
#include "optics/von_karman.hpp"

namespace sapps {
namespace {

std::shared_ptr<const AoSystem> make_system(const std::vector<std::string>& sets) {
  return std::make_shared<const AoSystem>(load_ao_config("thesis", sets, SAPPS_CONFIG_DIR));
}

std::vector<double> flat_couplings(AoEnv& env, uint64_t seed, int steps) {
  std::vector<double> obs, out;
  Info info;
  env.reset(seed, obs, info);
  Transition t;
  for (int s = 0; s < steps; ++s) {
    env.step_flat(t);
    out.push_back(t.info.get("coupling"));
  }
  return out;
}

TEST(AoEnvLayers, OneLayerThroughTheLayeredPathIsTheReferenceScreen) {
  // A Bufton profile without its jet is a constant 50 m/s: the same frozen flow as atmosphere.velocity = 50.
  const std::vector<std::string> common{"sim.precision=float64", "atmosphere.velocity=50"};
  auto reference = make_system(common);
  std::vector<std::string> layered = common;
  for (const char* s : {"atmosphere.wind_profile=bufton", "atmosphere.bufton_ground=50", "atmosphere.bufton_peak=0"})
    layered.push_back(s);
  auto one_layer = make_system(layered);
  ASSERT_EQ(one_layer->turbulence_layers().size(), 1u);
  EXPECT_NEAR(one_layer->turbulence_layers()[0].speed, 50.0, 1e-9);
  auto a = AoEnv::create(reference, 0, 3), b = AoEnv::create(one_layer, 0, 3);
  const auto ca = flat_couplings(*a, 3, 12), cb = flat_couplings(*b, 3, 12);
  for (size_t s = 0; s < ca.size(); ++s) EXPECT_NEAR(cb[s], ca[s], 1e-9 * ca[s]) << s;
}

TEST(AoEnvLayers, SeveralLayersMoveAtTheirOwnSpeeds) {
  auto system = make_system({"sim.precision=float32", "atmosphere.layers=4", "atmosphere.wind_profile=bufton"});
  const auto& layers = system->turbulence_layers();
  ASSERT_EQ(layers.size(), 4u);
  EXPECT_GT(layers.back().speed, layers.front().speed);  // the jet stream is aloft
  auto env = AoEnv::create(system, 1, 5);
  const auto c = flat_couplings(*env, 5, 6);
  for (size_t s = 1; s < c.size(); ++s) EXPECT_NE(c[s], c[s - 1]) << "frozen flow moves the screen";
  // The same seed, the same couplings; another env index, its own screens.
  EXPECT_EQ(flat_couplings(*env, 5, 6), c);
  EXPECT_NE(flat_couplings(*AoEnv::create(system, 2, 5), 5, 6), c);
  std::vector<double> obs;
  Info info;
  env->reset(5, obs, info);
  EXPECT_DOUBLE_EQ(info.get("r0"), r0_at(0.10, 2.2e-6, system->config().sim.wavelength));
  EXPECT_THROW(env->set_screen(std::vector<double>(system->pupil().size(), 0.0)), InputError);
  EXPECT_THROW(load_ao_config("thesis", {"atmosphere.layers=3", "atmosphere.mode=quasi_static"}, SAPPS_CONFIG_DIR),
               ConfigError);
}

TEST(AoEnvLayers, ZenithAngleScalesRzero) {
  auto system = make_system({"atmosphere.layers=2", "atmosphere.zenith_angle=60"});
  auto env = AoEnv::create(system, 0, 1);
  std::vector<double> obs;
  Info info;
  env->reset(1, obs, info);
  EXPECT_NEAR(info.get("r0"), r0_at(0.10, 2.2e-6, system->config().sim.wavelength) * std::pow(0.5, 0.6), 1e-12);
}

TEST(AoEnvPass, EpisodesFlyTheWindowsOfThePass) {
  auto system = make_system({"sim.precision=float32", "atmosphere.mode=pass", "atmosphere.layers=3", "pass.windows=5"});
  ASSERT_NE(system->leo_pass(), nullptr);
  const double r0_zenith = r0_at(0.10, 2.2e-6, system->config().sim.wavelength);
  for (int index : {0, 3}) {
    auto env = AoEnv::create(system, index, 2);
    std::vector<double> obs;
    Info info;
    env->reset(2, obs, info);
    for (int e = 0; e < 7; ++e) {
      const AoSystem::PassWindow w = system->pass_window(index + e);
      EXPECT_NEAR(info.get("elevation"), w.elevation * 180 / std::numbers::pi, 1e-9) << index << " " << e;
      EXPECT_NEAR(info.get("pass_time"), w.time, 1e-9);
      EXPECT_NEAR(info.get("r0"), r0_zenith * std::pow(std::cos(w.zenith_angle), 0.6), 1e-12);
      // The slew's apparent wind grows with altitude.
      EXPECT_GT(w.layer_speeds.back() - system->turbulence_layers().back().speed,
                w.layer_speeds.front() - system->turbulence_layers().front().speed);
      env->reset(std::nullopt, obs, info);
    }
  }
  // Window 2 of 5 is the closest approach (overhead: zenith angle 0); windows 0 and 4 are low and alike.
  EXPECT_NEAR(system->pass_window(2).zenith_angle, 0.0, 1e-9);
  EXPECT_NEAR(system->pass_window(0).elevation, system->pass_window(4).elevation, 1e-9);
  EXPECT_LT(system->pass_window(0).elevation, 0.5);
}

// Wind directions: each layer turned by atmosphere.wind_direction + wind_shear·h; in a pass the
// line of sight's sweep (along pass.track_direction) and the layer's own wind add as vectors.
TEST(AoEnvPass, TurnedWindsAndTheSweepAddAsVectors) {
  constexpr double kDeg = std::numbers::pi / 180;
  const std::vector<std::string> pass = {"sim.precision=float32", "atmosphere.mode=pass", "atmosphere.layers=3", "pass.windows=5"};
  auto along = make_system(pass);
  std::vector<std::string> turned = pass;
  turned.push_back("atmosphere.wind_direction=90");
  turned.push_back("atmosphere.wind_shear=2");
  auto system = make_system(turned);
  for (const TurbulenceLayer& l : along->turbulence_layers()) EXPECT_EQ(l.direction, 0.0);
  for (int w = 0; w < 5; ++w) {
    const auto wa = along->pass_window(w), wt = system->pass_window(w);
    ASSERT_EQ(wt.layer_directions.size(), 3u);
    for (size_t i = 0; i < 3; ++i) {
      const TurbulenceLayer& l = system->turbulence_layers()[i];
      EXPECT_NEAR(l.direction, (90 + 2 * l.altitude / 1000) * kDeg, 1e-12);
      EXPECT_EQ(wa.layer_directions[i], 0.0);  // unturned: the speeds simply add
      const double sweep = wa.layer_speeds[i] - l.speed;
      EXPECT_GT(sweep, 0);
      const double vx = l.speed * std::cos(l.direction) + sweep, vy = l.speed * std::sin(l.direction);
      EXPECT_NEAR(wt.layer_speeds[i], std::hypot(vx, vy), 1e-9 * wa.layer_speeds[i]) << w << " " << i;
      EXPECT_NEAR(wt.layer_directions[i], std::atan2(vy, vx), 1e-12) << w << " " << i;
    }
  }
  // The env flies it (the turned layers are drawn and moved), and a frozen screen cannot be turned.
  auto env = AoEnv::create(system, 1, 4);
  std::vector<double> obs;
  Info info;
  env->reset(4, obs, info);
  Transition t;
  env->step(std::vector<double>(env->action_space().size(), 0.0), t);
  EXPECT_GT(t.info.get("coupling"), 0.0);
  try {
    load_ao_config("thesis", {"atmosphere.mode=quasi_static", "atmosphere.wind_direction=30"}, SAPPS_CONFIG_DIR);
    ADD_FAILURE() << "a quasi-static screen took a wind direction";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "atmosphere.wind_direction");
  }
  // One turned layer in dynamic mode is the layered atmosphere too.
  auto one = make_system({"atmosphere.wind_direction=45"});
  ASSERT_EQ(one->turbulence_layers().size(), 1u);
  EXPECT_NEAR(one->turbulence_layers()[0].direction, 45 * kDeg, 1e-15);
  EXPECT_DOUBLE_EQ(one->turbulence_layers()[0].speed, 50.0);
}

TEST(AoEnvPass, ALowWindowCouplesLessThanTheZenith) {
  auto system = make_system({"sim.precision=float32", "atmosphere.mode=pass", "pass.windows=5"});
  double low = 0, high = 0;
  for (int i = 0; i < 10; ++i) {
    // Env index 5i is window 0 at its first episode; 5i + 2, the zenith window.
    for (double c : flat_couplings(*AoEnv::create(system, 5 * i, 9), 9, 4)) low += c;
    for (double c : flat_couplings(*AoEnv::create(system, 5 * i + 2, 9), 9, 4)) high += c;
  }
  EXPECT_LT(low, 0.8 * high);
}

}  // namespace
}  // namespace sapps
