// libFuzzer target: any TOML file and --set overrides given to the AO env's config loader
// (envs/ao/ao_config_io.cpp, core/config_registry.cpp, toml++ compiled in) either load, or are refused
// with ConfigError; nothing crashes. A config that loads is written out and read back to the same
// values (the promise of ao_config_to_toml, which run folders' config.toml rely on).
#include <cstdlib>

#include "core/error.hpp"
#include "envs/ao/ao_config_io.hpp"
#include "fuzz/config_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const sapps::fuzz::ConfigInput in = sapps::fuzz::split_config_input(data, size);
  const std::string& path = sapps::fuzz::scratch_path();
  sapps::fuzz::write_text(path, in.toml);
  sapps::AoConfig c;
  try {
    c = sapps::load_ao_config(path, in.overrides, SAPPS_CONFIG_DIR);
  } catch (const sapps::ConfigError&) {
    return 0;
  }
  sapps::fuzz::write_text(path, sapps::ao_config_to_toml(c));
  try {
    if (!sapps::ao_config_differences(c, sapps::load_ao_config(path, {}, SAPPS_CONFIG_DIR)).empty()) std::abort();
  } catch (const sapps::ConfigError&) {
    std::abort();  // what was written cannot be read back
  }
  return 0;
}
