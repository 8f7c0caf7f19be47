// Quadcopter configs: the presets load, errors name the key, TOML round-trips, the docs file is the
// generated reference.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "envs/quadcopter/quadcopter_config_io.hpp"

#include "tests/support/generated_doc.hpp"

namespace sapps {
namespace {

const std::string kConfigDir = SAPPS_CONFIG_DIR;

std::string error_of(const std::vector<std::string>& overrides, const std::string& preset = "quadcopter/hover") {
  try {
    load_quadcopter_config(preset, overrides, kConfigDir);
  } catch (const ConfigError& e) {
    return e.key() + " | " + e.what();
  }
  return "(no error)";
}

TEST(QuadcopterConfig, PresetsLoad) {
  const QuadcopterConfig hover = load_quadcopter_config("quadcopter/hover", {}, kConfigDir);
  EXPECT_TRUE(quadcopter_config_registry().differences(hover, QuadcopterConfig{}).empty());  // the thesis sim
  const QuadcopterConfig real = load_quadcopter_config("quadcopter/hover_realistic", {}, kConfigDir);
  EXPECT_TRUE(real.realistic.enabled);
  EXPECT_EQ(real.realistic.radio_latency, 0.004);
}

TEST(QuadcopterConfig, BadValuesNameTheKey) {
  EXPECT_NE(error_of({"quadcopter.dt=0"}).find("quadcopter.dt | "), std::string::npos);
  EXPECT_NE(error_of({"quadcopter.action_out_of_range=wrap"}).find("one of clip|error"), std::string::npos);
  EXPECT_NE(error_of({"quadcopter.radio_latency=0.2"}).find("must be in [0, quadcopter.dt)"), std::string::npos);
  EXPECT_NE(error_of({"quadcopter.target_hieght=1"}).find("did you mean quadcopter.target_height?"), std::string::npos);
  EXPECT_NE(error_of({}, "quadcopter/nope").find("no such quadcopter preset"), std::string::npos);
  EXPECT_NE(error_of({}, "quadcopter/" + std::string(300, 'a')).find("no such quadcopter preset"), std::string::npos);
}

TEST(QuadcopterConfig, TomlRoundTrips) {
  const QuadcopterConfig c =
      load_quadcopter_config("quadcopter/hover_realistic", {"quadcopter.floor_height=-inf", "quadcopter.seed=77"}, kConfigDir);
  const std::string path = (std::filesystem::temp_directory_path() / "sapps_quad_roundtrip.toml").string();
  std::ofstream(path) << quadcopter_config_to_toml(c);
  EXPECT_TRUE(quadcopter_config_registry().differences(c, load_quadcopter_config(path, {}, kConfigDir)).empty());
  std::filesystem::remove(path);
}

TEST(QuadcopterConfigDocs, DocsFileIsTheGeneratedReference) {
  test::expect_generated_doc("docs/quadcopter-config.md", quadcopter_config_reference_markdown(), "SAPPS_REGENERATE_DOCS=1 <build>/tests/test_envs --gtest_filter=QuadcopterConfigDocs.*");
}

}  // namespace
}  // namespace sapps
