// Every way a configuration can be wrong, and what the error says.
#include <gtest/gtest.h>

#include "tests/support/temp_config.hpp"

#include <atomic>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <unistd.h>
#include <vector>

#include "core/error.hpp"
#include "envs/ao/ao_config.hpp"
#include "envs/ao/ao_config_io.hpp"

namespace sapps {
namespace {

const std::string kConfigDir = SAPPS_CONFIG_DIR;

std::string write_temp(const std::string& text, const std::string& name = "config.toml") {
  return testing_util::write_temp_config(text, name);
}

// Runs f, which must throw ConfigError, and returns the error.
ConfigError config_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected ConfigError, got: " << e.what();
    return ConfigError("", "");
  }
  ADD_FAILURE() << "expected ConfigError, nothing was thrown";
  return ConfigError("", "");
}

ConfigError load_error(const std::string& toml_text) {
  return config_error([&] { load_ao_config(write_temp(toml_text), {}, kConfigDir); });
}
ConfigError override_error(const std::string& assignment) {
  return config_error([&] { load_ao_config("thesis", {assignment}, kConfigDir); });
}

std::string what(const ConfigError& e) { return e.what(); }

// ---------------------------------------------------------------------------------------------------
// Unknown keys
// ---------------------------------------------------------------------------------------------------

TEST(ConfigErrors, UnknownKeySuggestsTheClosest) {
  const ConfigError e = load_error("[atmosphere]\nr00 = 0.1\n");
  EXPECT_EQ(e.key(), "atmosphere.r00");
  EXPECT_EQ(what(e).rfind("config key 'atmosphere.r00': unknown key; did you mean atmosphere.r0?", 0), 0u) << what(e);
  EXPECT_NE(what(e).find(":2:1)"), std::string::npos) << "the location in the file: " << what(e);

  const ConfigError o = override_error("atmosphere.r00=0.1");
  EXPECT_EQ(o.key(), "atmosphere.r00");
  EXPECT_NE(what(o).find("did you mean atmosphere.r0?"), std::string::npos) << what(o);

  // A misspelt section.
  EXPECT_NE(what(load_error("[atmosfere]\nvelocity = 5\n")).find("did you mean atmosphere.velocity?"), std::string::npos);
  // A key of another section: the same name elsewhere.
  EXPECT_NE(what(override_error("sim.r0=0.1")).find("did you mean atmosphere.r0?"), std::string::npos);
  // Nothing close: the keys of the section are listed.
  const std::string far = what(override_error("episode.zzzzzzzzzzzz=1"));
  EXPECT_NE(far.find("the keys of [episode] are: steps flat_mirror_at_reset"), std::string::npos) << far;
  const std::string far_section = what(override_error("qqqqqqqqqq.zzzzzzzzzzzz=1"));
  EXPECT_NE(far_section.find("the sections are: [sim] [atmosphere]"), std::string::npos) << far_section;
}

TEST(ConfigErrors, KeysOutsideTheirSection) {
  // A top-level value that should be a section.
  const ConfigError s = load_error("sim = 3\n");
  EXPECT_EQ(s.key(), "sim");
  EXPECT_NE(what(s).find("is a section"), std::string::npos);
  // A nested table under a section is no key.
  const ConfigError n = load_error("[sim.pupil_pixels]\nx = 1\n");
  EXPECT_EQ(n.key(), "sim.pupil_pixels");
  EXPECT_NE(what(n).find("expected an integer, got a table"), std::string::npos) << what(n);
  const ConfigError u = load_error("[sim.extra]\nx = 1\n");
  EXPECT_EQ(u.key(), "sim.extra");
  EXPECT_NE(what(u).find("unknown key"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------------
// Types
// ---------------------------------------------------------------------------------------------------

TEST(ConfigErrors, WrongTypeNamesTheExpectedType) {
  const ConfigError f = load_error("[atmosphere]\nr0 = \"big\"\n");
  EXPECT_EQ(f.key(), "atmosphere.r0");
  EXPECT_NE(what(f).find("expected a float (an integer is accepted), got a string"), std::string::npos) << what(f);

  const ConfigError i = load_error("[sim]\npupil_pixels = 240.0\n");
  EXPECT_EQ(i.key(), "sim.pupil_pixels");
  EXPECT_NE(what(i).find("expected an integer, got a float"), std::string::npos) << what(i);

  const ConfigError b = load_error("[atmosphere]\nenabled = 1\n");
  EXPECT_NE(what(b).find("expected a boolean (true or false), got an integer"), std::string::npos) << what(b);

  const ConfigError s = load_error("[atmosphere]\nmode = 3\n");
  EXPECT_NE(what(s).find("expected a string, got an integer"), std::string::npos) << what(s);

  const ConfigError a = load_error("[atmosphere]\nr0 = [0.1, 0.2]\n");
  EXPECT_NE(what(a).find("got an array"), std::string::npos) << what(a);
}

TEST(ConfigErrors, OverrideValuesParsedPerType) {
  EXPECT_NE(what(override_error("atmosphere.enabled=yes")).find("expected a boolean"), std::string::npos);
  EXPECT_NE(what(override_error("atmosphere.enabled=1")).find("expected a boolean"), std::string::npos);
  EXPECT_NE(what(override_error("sim.pupil_pixels=128.0")).find("expected an integer, got '128.0'"), std::string::npos);
  EXPECT_NE(what(override_error("sim.pupil_pixels=12x")).find("expected an integer"), std::string::npos);
  EXPECT_NE(what(override_error("sim.seed=99999999999999999999")).find("too large"), std::string::npos);
  EXPECT_NE(what(override_error("atmosphere.r0=abc")).find("expected a float"), std::string::npos);
  EXPECT_NE(what(override_error("atmosphere.r0=")).find("expected a float"), std::string::npos);
  EXPECT_NE(what(override_error("atmosphere.r0=0.1m")).find("expected a float"), std::string::npos);
}

TEST(ConfigErrors, MalformedOverride) {
  const ConfigError e = override_error("atmosphere.r0");
  EXPECT_EQ(e.key(), "atmosphere.r0");
  EXPECT_NE(what(e).find("malformed override: expected section.name=value"), std::string::npos) << what(e);
  EXPECT_NE(what(override_error("=3")).find("malformed override"), std::string::npos);
  AoConfig c;
  EXPECT_THROW(apply_override(c, ""), ConfigError);
}

// ---------------------------------------------------------------------------------------------------
// Ranges
// ---------------------------------------------------------------------------------------------------

TEST(ConfigErrors, OutOfRangeNamesKeyAndRange) {
  const ConfigError r0 = load_error("[atmosphere]\nr0 = -0.1\n");
  EXPECT_EQ(r0.key(), "atmosphere.r0");
  EXPECT_NE(what(r0).find("must be > 0, got -0.1"), std::string::npos) << what(r0);
  EXPECT_NE(what(override_error("atmosphere.r0=0")).find("must be > 0, got 0"), std::string::npos);

  const ConfigError mode = override_error("atmosphere.mode=frozen");
  EXPECT_EQ(mode.key(), "atmosphere.mode");
  EXPECT_NE(what(mode).find("must be one of quasi_static|semi_dynamic|dynamic|pass, got \"frozen\""), std::string::npos)
      << what(mode);

  const ConfigError odd = override_error("sim.pupil_pixels=17");
  EXPECT_NE(what(odd).find("must be in [16, 2048] and even, got 17"), std::string::npos) << what(odd);
  EXPECT_NE(what(override_error("sim.pupil_pixels=4096")).find("in [16, 2048]"), std::string::npos);
  EXPECT_NE(what(override_error("sim.pupil_pixels=14")).find("in [16, 2048]"), std::string::npos);
  // A value beyond int, for an int key, is a range error, not a silent truncation.
  EXPECT_NE(what(override_error("sim.pupil_pixels=4294967536")).find("in [16, 2048]"), std::string::npos);

  EXPECT_NE(what(override_error("atmosphere.velocity=500.5")).find("must be in [0, 500], got 500.5"), std::string::npos);
  EXPECT_NE(what(override_error("detector.pixels=1")).find("must be in [2, 64], got 1"), std::string::npos);
  EXPECT_NE(what(override_error("detector.subsamples=0")).find("must be in [1, 64]"), std::string::npos);
  // The piston is never an action: one mode would leave no action.
  EXPECT_NE(what(override_error("dm.num_modes=1")).find("must be in [2, 1000], got 1"), std::string::npos);
  EXPECT_NE(what(override_error("fiber.core_radius=0")).find("must be in (0, 0.001]"), std::string::npos);
  EXPECT_NE(what(override_error("fiber.numerical_aperture=1")).find("must be in (0, 1)"), std::string::npos);
  EXPECT_NE(what(override_error("reward.coupling_normaliser=-1")).find("must be >= 0"), std::string::npos);
  EXPECT_NE(what(override_error("sim.seed=-1")).find("must be >= 0"), std::string::npos);

  // The boundaries themselves: closed ends accepted, zero-means-auto keys accept 0.
  for (const char* ok : {"atmosphere.velocity=0", "atmosphere.velocity=500", "sim.pupil_pixels=16", "sim.pupil_pixels=2048",
                         "detector.pixels=64", "reward.coupling_normaliser=0", "observation.max=0", "fiber.focal_length=0",
                         "fiber.mode_field_radius=0"})
    EXPECT_NO_THROW(load_ao_config("thesis", {ok}, kConfigDir)) << ok;
}

TEST(ConfigErrors, NonFiniteFloatsRejected) {
  EXPECT_NE(what(load_error("[atmosphere]\nouter_scale = inf\n")).find("must be > 0, got inf"), std::string::npos);
  EXPECT_NE(what(load_error("[reward]\nthreshold = nan\n")).find("must be any finite value"), std::string::npos);
  EXPECT_THROW(load_ao_config("thesis", {"reward.threshold=inf"}, kConfigDir), ConfigError);
}

TEST(ConfigErrors, ValidateChecksStructsFilledInCode) {
  AoConfig c;
  validate_ao_config(c);
  c.atmosphere.r0 = -1;
  EXPECT_EQ(config_error([&] { validate_ao_config(c); }).key(), "atmosphere.r0");
  c = AoConfig{};
  c.detector.type = "ccd";
  EXPECT_EQ(config_error([&] { validate_ao_config(c); }).key(), "detector.type");
  c = AoConfig{};
  c.sim.pupil_pixels = 241;
  EXPECT_EQ(config_error([&] { validate_ao_config(c); }).key(), "sim.pupil_pixels");
}

// ---------------------------------------------------------------------------------------------------
// Cross-key checks
// ---------------------------------------------------------------------------------------------------

TEST(ConfigErrors, CrossKeyChecks) {
  // Tip-tilt edge bands must not overlap: 2·2 > 3.
  const ConfigError tilt = override_error("detector.pixels=3");
  EXPECT_EQ(tilt.key(), "reward.tilt_edge_width");
  EXPECT_NE(what(tilt).find("2·2 > detector.pixels = 3"), std::string::npos) << what(tilt);
  EXPECT_NO_THROW(load_ao_config("thesis", {"detector.pixels=3", "reward.tilt_weight=0"}, kConfigDir));
  EXPECT_NO_THROW(load_ao_config("thesis", {"detector.pixels=4"}, kConfigDir));
  // The order of overrides does not matter: cross checks run after all of them.
  EXPECT_NO_THROW(load_ao_config("thesis", {"reward.tilt_edge_width=3", "detector.pixels=6"}, kConfigDir));

  // reference_std rescales by the surface std: a zero action with no piston has none.
  const ConfigError piston = override_error("dm.piston_weight=0");
  EXPECT_EQ(piston.key(), "dm.piston_weight");
  EXPECT_NO_THROW(load_ao_config("thesis", {"dm.piston_weight=0", "dm.normalisation=stroke"}, kConfigDir));

  // float16 cannot hold a bound above 65504.
  EXPECT_EQ(override_error("observation.max=70000").key(), "observation.max");
  EXPECT_NO_THROW(load_ao_config("thesis", {"observation.max=70000", "observation.dtype=float32"}, kConfigDir));
}

// ---------------------------------------------------------------------------------------------------
// Files and presets
// ---------------------------------------------------------------------------------------------------

TEST(ConfigErrors, MalformedTomlNamesFileLineAndColumn) {
  const std::string path = write_temp("[sim]\npupil_pixels = 240\nwavelength = = 1.5e-6\n");
  const ConfigError e = config_error([&] { load_ao_config(path, {}, kConfigDir); });
  EXPECT_EQ(e.key(), path);
  EXPECT_NE(what(e).find("malformed TOML at line 3, column"), std::string::npos) << what(e);

  const ConfigError dup = load_error("[sim]\nseed = 1\nseed = 2\n");
  EXPECT_NE(what(dup).find("malformed TOML at line 3"), std::string::npos) << what(dup);
}

TEST(ConfigErrors, UnknownPresetListsPresets) {
  const ConfigError e = config_error([&] { load_ao_config("thesys", {}, kConfigDir); });
  EXPECT_EQ(e.key(), "thesys");
  EXPECT_NE(what(e).find("unknown preset; available presets: "), std::string::npos) << what(e);
  EXPECT_NE(what(e).find("physical"), std::string::npos) << what(e);
  EXPECT_NE(what(e).find("thesis"), std::string::npos) << what(e);
  // A name longer than the file system allows is an unknown preset too, not a filesystem_error.
  const std::string too_long(300, 'a');
  EXPECT_EQ(config_error([&] { load_ao_config(too_long, {}, kConfigDir); }).key(), too_long);
  EXPECT_EQ(config_error([&] { load_ao_config(too_long + ".toml", {}, kConfigDir); }).key(), too_long + ".toml");

  // In a directory of our own the list is exact.
  const std::string dir = std::filesystem::path(write_temp("", "b.toml")).parent_path().string();
  std::ofstream(dir + "/a.toml") << "";
  std::ofstream(dir + "/notes.txt") << "";
  const ConfigError mine = config_error([&] { load_ao_config("c", {}, dir); });
  EXPECT_NE(what(mine).find("available presets: a, b (the .toml files in " + dir + ")"), std::string::npos) << what(mine);
  EXPECT_NO_THROW(load_ao_config("a", {}, dir));  // an empty file is the defaults
}

TEST(ConfigErrors, MissingFile) {
  const ConfigError e = config_error([&] { load_ao_config("/nonexistent/x.toml", {}, kConfigDir); });
  EXPECT_EQ(e.key(), "/nonexistent/x.toml");
  EXPECT_NE(what(e).find("no such config file"), std::string::npos);
}

}  // namespace
}  // namespace sapps
