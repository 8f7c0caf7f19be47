// libFuzzer target: any TOML file and --set overrides given to the training config loader
// (exp/train_config_io.cpp with the AO, MuJoCo and quadcopter sections it holds, toml++ compiled in)
// either load, or are refused with ConfigError; nothing crashes. A config that loads is written out
// and read back to the same text (a run folder's config.toml is what --resume compares against).
#include <cstdlib>

#include "core/error.hpp"
#include "exp/train_config_io.hpp"
#include "fuzz/config_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const sapps::fuzz::ConfigInput in = sapps::fuzz::split_config_input(data, size);
  const std::string& path = sapps::fuzz::scratch_path();
  sapps::fuzz::write_text(path, in.toml);
  std::string text;
  try {
    text = sapps::train_config_to_toml(sapps::load_train_config(path, in.overrides, SAPPS_CONFIG_DIR));
  } catch (const sapps::ConfigError&) {
    return 0;
  }
  sapps::fuzz::write_text(path, text);
  try {
    if (sapps::train_config_to_toml(sapps::load_train_config(path, {}, SAPPS_CONFIG_DIR)) != text) std::abort();
  } catch (const sapps::ConfigError&) {
    std::abort();  // what was written cannot be read back
  }
  return 0;
}
