// A text value must be valid UTF-8: what is not cannot be written back as TOML, so a run folder's
// config.toml written from it could not be read again (found by fuzz/fuzz_ao_config.cpp).
#include <gtest/gtest.h>

#include "tests/support/temp_config.hpp"

#include <string>

#include "core/error.hpp"
#include "envs/ao/ao_config_io.hpp"
#include "exp/train_config_io.hpp"

namespace sapps {
namespace {

std::string override_error(const std::string& assignment) {
  try {
    load_ao_config("thesis", {assignment}, SAPPS_CONFIG_DIR);
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "atmosphere.screen_file");
    return e.what();
  }
  return "accepted";
}

TEST(ConfigUtf8, AnOverrideThatIsNotUtf8IsRefusedNamingTheKeyAndByte) {
  const std::string e = override_error("atmosphere.screen_file=a \x9e\xd1.npy");
  EXPECT_NE(e.find("not valid UTF-8"), std::string::npos) << e;
  EXPECT_NE(e.find("byte 2"), std::string::npos) << e;
  EXPECT_NE(override_error("atmosphere.screen_file=\xc0\xaf").find("UTF-8"), std::string::npos);      // overlong '/'
  EXPECT_NE(override_error("atmosphere.screen_file=\xed\xa0\x80").find("UTF-8"), std::string::npos);  // a surrogate
  EXPECT_NE(override_error("atmosphere.screen_file=\xf4\x90\x80\x80").find("UTF-8"), std::string::npos);  // > U+10FFFF
  EXPECT_NE(override_error("atmosphere.screen_file=a\xe2\x82").find("UTF-8"), std::string::npos);     // cut short
}

TEST(ConfigUtf8, Utf8TextIsKeptAndWrittenBackExactly) {
  const std::string name = "sch\xc3\xb6n \xe2\x82\xac \xf0\x9f\x94\xad.npy";  // 2-, 3- and 4-byte characters
  const AoConfig c = load_ao_config("thesis", {"atmosphere.screen_file=" + name}, SAPPS_CONFIG_DIR);
  EXPECT_EQ(c.atmosphere.screen_file, name);
  const AoConfig back = load_ao_config(testing_util::write_temp_config(ao_config_to_toml(c)), {}, SAPPS_CONFIG_DIR);
  EXPECT_EQ(back.atmosphere.screen_file, name);
}

TEST(ConfigUtf8, ATrainingOverrideThatIsNotUtf8IsRefused) {
  EXPECT_THROW(load_train_config("ao/v50/sapps", {"plant.command=run \xff"}, SAPPS_CONFIG_DIR), ConfigError);
}

}  // namespace
}  // namespace sapps
