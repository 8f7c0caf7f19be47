// Presets, overrides of every type, TOML round trip, the docs file.
#include <gtest/gtest.h>

#include "tests/support/temp_config.hpp"

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

#include "core/error.hpp"
#include "envs/ao/ao_config.hpp"
#include "envs/ao/ao_config_io.hpp"

#include "tests/support/generated_doc.hpp"

namespace sapps {
namespace {

const std::string kConfigDir = SAPPS_CONFIG_DIR;

std::string write_temp(const std::string& text) { return testing_util::write_temp_config(text); }

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(ConfigPresets, AvailablePresetsAreTheTomlFiles) {
  const std::vector<std::string> presets = ao_config_presets(kConfigDir);
  EXPECT_NE(std::find(presets.begin(), presets.end(), "thesis"), presets.end());
  EXPECT_NE(std::find(presets.begin(), presets.end(), "physical"), presets.end());
  EXPECT_TRUE(std::is_sorted(presets.begin(), presets.end()));
}

// The thesis preset restates the struct defaults (the embedded default is the thesis environment).
TEST(ConfigPresets, ThesisEqualsStructDefaults) {
  const AoConfig thesis = load_ao_config("thesis", {}, kConfigDir);
  EXPECT_EQ(ao_config_differences(thesis, AoConfig{}), std::vector<std::string>{});
  EXPECT_EQ(thesis.atmosphere.shift_interpolation, "spline5");
}

// The reference environment of A§0, checked against the reference's numbers, not the struct.
TEST(ConfigPresets, ThesisIsTheReferenceEnvironment) {
  const AoConfig c = load_ao_config("thesis", {}, kConfigDir);
  EXPECT_EQ(c.sim.pupil_pixels, 240);
  EXPECT_EQ(c.sim.telescope_diameter, 0.5);
  EXPECT_EQ(c.sim.wavelength, 1.5e-6);
  EXPECT_EQ(c.sim.science_wavelength, 2.2e-6);
  EXPECT_EQ(c.sim.precision, "float64");
  EXPECT_TRUE(c.atmosphere.enabled);
  EXPECT_EQ(c.atmosphere.mode, "dynamic");
  EXPECT_EQ(c.atmosphere.r0, 0.10);
  EXPECT_EQ(c.atmosphere.r0_wavelength, 2.2e-6);
  EXPECT_EQ(c.atmosphere.outer_scale, 10.0);
  EXPECT_EQ(c.atmosphere.velocity, 50.0);
  EXPECT_EQ(c.atmosphere.time_step, 1e-4);
  EXPECT_EQ(c.atmosphere.shift_interpolation, "spline5");
  EXPECT_EQ(c.atmosphere.static_oversampling, 16);
  EXPECT_EQ(c.atmosphere.screen_file, "");
  EXPECT_EQ(c.fiber.type, "step_index");
  EXPECT_EQ(c.fiber.core_radius, 9e-6);
  EXPECT_EQ(c.fiber.numerical_aperture, 0.14);
  EXPECT_EQ(c.fiber.length, 10.0);
  EXPECT_EQ(c.fiber.focal_length, 0.0);  // auto = D/(2 NA), the hard-coded 1.785714 m
  EXPECT_EQ(c.fiber.focal_pixels, 128);
  EXPECT_EQ(c.fiber.focal_extent, 52.5e-6);
  EXPECT_EQ(c.detector.type, "point");
  EXPECT_EQ(c.detector.pixels, 5);
  EXPECT_EQ(c.detector.extent, 52.5e-6);
  EXPECT_FALSE(c.detector.shot_noise);
  EXPECT_EQ(c.dm.type, "modal");
  EXPECT_EQ(c.dm.basis, "zernike");
  EXPECT_EQ(c.dm.num_modes, 10);
  EXPECT_EQ(c.dm.normalisation, "reference_std");
  EXPECT_EQ(c.dm.c_mult, 0.2);
  EXPECT_EQ(c.dm.piston_weight, 1.0);
  EXPECT_EQ(c.dm.c_rand, 1.0);
  EXPECT_EQ(c.action.bound, 1.0);
  EXPECT_EQ(c.action.out_of_range, "clip");
  EXPECT_EQ(c.observation.dtype, "float16");
  EXPECT_EQ(c.observation.max, 3.017);
  EXPECT_EQ(c.reward.coupling_weight, 1.0);
  EXPECT_EQ(c.reward.coupling_normaliser, 0.757);
  EXPECT_EQ(c.reward.tilt_weight, 0.05);
  EXPECT_EQ(c.reward.tilt_edge_width, 2);
  EXPECT_EQ(c.reward.ssim_weight, 0.0);
  EXPECT_EQ(c.reward.strehl_weight, 0.0);
  EXPECT_FALSE(c.reward.threshold_enabled);
  EXPECT_EQ(c.episode.steps, 20);
  EXPECT_FALSE(c.episode.flat_mirror_at_reset);
  EXPECT_EQ(c.shack_hartmann.lenslets, 12);
  EXPECT_EQ(c.shack_hartmann.f_number, 50.0);
  EXPECT_TRUE(c.shack_hartmann.photon_noise);
  EXPECT_EQ(c.shack_hartmann.star_magnitude, -5.0);
  EXPECT_EQ(c.shack_hartmann.gain, 0.3);
  EXPECT_EQ(c.shack_hartmann.leakage, 0.01);
  EXPECT_EQ(c.shack_hartmann.iterations, 10);
  EXPECT_EQ(c.shack_hartmann.calibration, "reference");
  EXPECT_EQ(c.shack_hartmann.rcond, 1e-3);
}

// physical.toml: each §12 fix, and the thesis values it keeps.
TEST(ConfigPresets, PhysicalFixesTheOddities) {
  const AoConfig c = load_ao_config("physical", {}, kConfigDir);
  EXPECT_EQ(c.fiber.type, "single_mode");
  EXPECT_EQ(c.fiber.mode_field_radius, 0.0);
  EXPECT_EQ(c.fiber.focal_length, 0.0);
  EXPECT_EQ(c.sim.wavelength, 1.55e-6);
  EXPECT_EQ(c.atmosphere.r0_wavelength, 1.55e-6);
  EXPECT_EQ(c.sim.science_wavelength, 1.55e-6);
  EXPECT_EQ(c.sim.pupil_pixels, 128);
  EXPECT_EQ(c.detector.type, "pixel");
  EXPECT_EQ(c.detector.subsamples, 4);
  EXPECT_EQ(c.detector.pixels, 5);
  EXPECT_EQ(c.observation.dtype, "float32");
  EXPECT_EQ(c.observation.max, 0.0);
  EXPECT_EQ(c.dm.normalisation, "stroke");
  EXPECT_EQ(c.dm.piston_weight, 0.0);
  EXPECT_EQ(c.reward.coupling_normaliser, 0.0);
  EXPECT_EQ(c.atmosphere.shift_interpolation, "cubic");
  EXPECT_EQ(c.sim.precision, "float32");
  EXPECT_EQ(c.shack_hartmann.calibration, "corrected");

  // Everything not named above is the thesis value.
  const AoConfig thesis = load_ao_config("thesis", {}, kConfigDir);
  const std::vector<std::string> expected = {
      "sim.precision",          "sim.pupil_pixels",          "sim.wavelength",
      "sim.science_wavelength", "atmosphere.r0_wavelength",  "atmosphere.shift_interpolation", "atmosphere.stencil_extra_pixel_p",
      "dm.normalisation",       "dm.piston_weight",          "fiber.type",
      "detector.type",          "observation.dtype",         "observation.max",
      "reward.coupling_normaliser", "shack_hartmann.calibration"};
  EXPECT_EQ(ao_config_differences(c, thesis), expected);
}

TEST(ConfigPresets, PresetFilesSetEveryKey) {
  for (const std::string preset : {"thesis", "physical"}) {
    const std::string text = read_file(kConfigDir + "/" + preset + ".toml");
    for (const std::string& key : ao_config_keys()) {
      const std::string leaf = key.substr(key.find('.') + 1);
      EXPECT_NE(text.find("\n" + leaf + " = "), std::string::npos) << preset << ".toml does not set " << key;
    }
  }
}

TEST(ConfigPresets, PathAndEmptyName) {
  const AoConfig by_path = load_ao_config(kConfigDir + "/physical.toml", {}, "/nonexistent");
  EXPECT_EQ(by_path.fiber.type, "single_mode");
  const AoConfig defaults = load_ao_config("", {}, kConfigDir);
  EXPECT_TRUE(ao_config_differences(defaults, AoConfig{}).empty());
  // A partial file keeps the defaults for the keys it leaves out.
  const AoConfig partial = load_ao_config(write_temp("[atmosphere]\nr0 = 0.2\n"), {}, kConfigDir);
  EXPECT_EQ(ao_config_differences(partial, AoConfig{}), std::vector<std::string>{"atmosphere.r0"});
  EXPECT_EQ(partial.atmosphere.r0, 0.2);
}

TEST(ConfigPresets, RequiredKeysExist) {
  const std::vector<std::string> keys = ao_config_keys();
  for (const char* key : {"atmosphere.enabled", "atmosphere.mode", "atmosphere.r0", "atmosphere.velocity",
                          "atmosphere.screen_file", "sim.precision", "shack_hartmann.photon_noise"})
    EXPECT_NE(std::find(keys.begin(), keys.end(), key), keys.end()) << key;
  // One registry entry per member of AoConfig: sim 6, atmosphere 23, dm 12, action 2, fiber 8, detector 7,
  // observation 2, reward 8, pass 5, episode 2, shack_hartmann 10, spgd 3.
  EXPECT_EQ(keys.size(), 88u);
  std::vector<std::string> sorted = keys;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(std::adjacent_find(sorted.begin(), sorted.end()), sorted.end()) << "duplicate key";
}

// ---------------------------------------------------------------------------------------------------
// Overrides
// ---------------------------------------------------------------------------------------------------

TEST(ConfigOverrides, EveryType) {
  AoConfig c;
  apply_override(c, "atmosphere.enabled=false");  // bool
  EXPECT_FALSE(c.atmosphere.enabled);
  apply_override(c, "atmosphere.enabled=true");
  EXPECT_TRUE(c.atmosphere.enabled);
  apply_override(c, "sim.pupil_pixels=128");  // int
  EXPECT_EQ(c.sim.pupil_pixels, 128);
  apply_override(c, "sim.seed=123456789012");  // 64-bit int
  EXPECT_EQ(c.sim.seed, 123456789012LL);
  apply_override(c, "atmosphere.time_step=1e-4");  // float, exponent form
  EXPECT_EQ(c.atmosphere.time_step, 1e-4);
  apply_override(c, "atmosphere.r0=0.25");  // float, decimal
  EXPECT_EQ(c.atmosphere.r0, 0.25);
  apply_override(c, "atmosphere.velocity=5");  // an integer for a float
  EXPECT_EQ(c.atmosphere.velocity, 5.0);
  apply_override(c, "shack_hartmann.star_magnitude=-2.5");  // negative float
  EXPECT_EQ(c.shack_hartmann.star_magnitude, -2.5);
  apply_override(c, "atmosphere.mode=quasi_static");  // enum, no quotes
  EXPECT_EQ(c.atmosphere.mode, "quasi_static");
  apply_override(c, "atmosphere.mode=\"semi_dynamic\"");  // enum, quoted
  EXPECT_EQ(c.atmosphere.mode, "semi_dynamic");
  apply_override(c, "atmosphere.screen_file=/data/screen 1.npy");  // free string with a space
  EXPECT_EQ(c.atmosphere.screen_file, "/data/screen 1.npy");
  apply_override(c, "atmosphere.screen_file=");  // empty string clears it
  EXPECT_EQ(c.atmosphere.screen_file, "");
  apply_override(c, "  reward.tilt_weight = 0.1  ");  // spaces around key and value
  EXPECT_EQ(c.reward.tilt_weight, 0.1);
  apply_override(c, "episode.steps=+30");  // explicit plus sign
  EXPECT_EQ(c.episode.steps, 30);
}

TEST(ConfigOverrides, AppliedInOrderAfterTheFile) {
  const AoConfig c = load_ao_config("thesis", {"atmosphere.velocity=5", "atmosphere.velocity=500", "sim.seed=7"},
                                    kConfigDir);
  EXPECT_EQ(c.atmosphere.velocity, 500.0);
  EXPECT_EQ(c.sim.seed, 7);
  EXPECT_EQ(c.atmosphere.shift_interpolation, "spline5");  // the file's value survives
}

TEST(ConfigOverrides, ValueStringForLogging) {
  const AoConfig c = load_ao_config("thesis", {}, kConfigDir);
  EXPECT_EQ(ao_config_value_string(c, "atmosphere.r0"), "0.1");
  EXPECT_EQ(ao_config_value_string(c, "atmosphere.time_step"), "1e-4");
  EXPECT_EQ(ao_config_value_string(c, "atmosphere.outer_scale"), "10.0");
  EXPECT_EQ(ao_config_value_string(c, "sim.pupil_pixels"), "240");
  EXPECT_EQ(ao_config_value_string(c, "atmosphere.enabled"), "true");
  EXPECT_EQ(ao_config_value_string(c, "atmosphere.mode"), "dynamic");
  EXPECT_EQ(ao_config_value_string(c, "fiber.focal_extent"), "5.25e-5");
  EXPECT_THROW(ao_config_value_string(c, "atmosphere.r00"), ConfigError);
}

// ---------------------------------------------------------------------------------------------------
// Round trip and docs
// ---------------------------------------------------------------------------------------------------

void expect_round_trip(const AoConfig& c) {
  const std::string text = ao_config_to_toml(c);
  const AoConfig back = load_ao_config(write_temp(text), {}, kConfigDir);
  EXPECT_TRUE(ao_config_differences(back, c).empty()) << text;
  // Every key is written.
  for (const std::string& key : ao_config_keys()) {
    const std::string leaf = key.substr(key.find('.') + 1);
    EXPECT_NE(text.find("\n" + leaf + " = "), std::string::npos) << key;
  }
  EXPECT_EQ(ao_config_to_toml(back), text);
}

TEST(ConfigRoundTrip, PresetsAndAwkwardValues) {
  expect_round_trip(load_ao_config("thesis", {}, kConfigDir));
  expect_round_trip(load_ao_config("physical", {}, kConfigDir));
  AoConfig odd;
  odd.atmosphere.r0 = 0.1 + 0.2;  // 0.30000000000000004: needs all 17 digits
  odd.atmosphere.time_step = 1.0 / 3.0 * 1e-4;
  odd.sim.seed = 9007199254740993LL;  // not representable as a double
  odd.atmosphere.screen_file = "dir with \"quotes\"\\and\tbackslash.npy";
  odd.reward.threshold = -1e-300;
  odd.shack_hartmann.star_magnitude = -30;
  odd.dm.stroke = 1e-4;
  validate_ao_config(odd);
  expect_round_trip(odd);
  EXPECT_EQ(load_ao_config(write_temp(ao_config_to_toml(odd)), {}, kConfigDir).atmosphere.screen_file,
            odd.atmosphere.screen_file);
}

TEST(ConfigDocs, DocsFileIsTheGeneratedReference) {
  test::expect_generated_doc("docs/config.md", ao_config_reference_markdown(), "SAPPS_REGENERATE_DOCS=1 <build>/tests/test_envs --gtest_filter=ConfigDocs.*");
}

TEST(ConfigDocs, ReferenceHasEveryKeyWithTypeDefaultAndRange) {
  const std::string md = ao_config_reference_markdown();
  for (const std::string& key : ao_config_keys()) EXPECT_NE(md.find("| `" + key + "` |"), std::string::npos) << key;
  EXPECT_NE(md.find("| `atmosphere.r0` | float | `0.1` | > 0 |"), std::string::npos);
  EXPECT_NE(md.find("| `sim.pupil_pixels` | int | `240` | in [16, 2048] and even |"), std::string::npos);
  EXPECT_NE(md.find("| `atmosphere.mode` | enum | `dynamic` | `quasi_static` \\| `semi_dynamic` \\| `dynamic` \\| `pass` |"),
            std::string::npos);
  EXPECT_NE(md.find("| `reward.coupling_normaliser` | float | `0.757` | >= 0 |"), std::string::npos);
  EXPECT_NE(md.find("| `atmosphere.screen_file` | string | `\"\"` | any string |"), std::string::npos);
  // The zero-means-auto conventions are in the docs of their keys.
  for (const char* key : {"fiber.focal_length", "fiber.mode_field_radius", "observation.max", "reward.coupling_normaliser"}) {
    const auto at = md.find("| `" + std::string(key) + "` |");
    ASSERT_NE(at, std::string::npos);
    const std::string row = md.substr(at, md.find('\n', at) - at);
    EXPECT_NE(row.find("0 = auto"), std::string::npos) << row;
  }
}

}  // namespace
}  // namespace sapps
