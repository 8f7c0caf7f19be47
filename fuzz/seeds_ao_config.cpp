// Writes the AO config fuzzer's starting corpus: the presets as written, every key as
// ao_config_to_toml writes it, and overrides of each kind (a float, an enum, a string, a bool).
#include <filesystem>
#include <fstream>
#include <sstream>

#include "envs/ao/ao_config_io.hpp"
#include "fuzz/config_input.hpp"

using namespace sapps;

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const std::string dir = std::string(argv[1]) + "/";
  const std::vector<std::string> sets = {"atmosphere.r0=0.25", "sim.precision=float32", "atmosphere.screen_file=\"a b.npy\"",
                                         "atmosphere.enabled=false", "dm.num_modes=+9"};
  int n = 0;
  for (const std::string preset : {"thesis", "physical"}) {
    std::ifstream in(std::string(SAPPS_CONFIG_DIR) + "/" + preset + ".toml");
    std::stringstream text;
    text << in.rdbuf();
    fuzz::write_text(dir + preset, text.str());
    fuzz::write_text(dir + preset + "_set", fuzz::join_config_input(text.str(), sets));
    fuzz::write_text(dir + preset + "_all", ao_config_to_toml(load_ao_config(preset, {}, SAPPS_CONFIG_DIR)));
    ++n;
  }
  fuzz::write_text(dir + "defaults", ao_config_to_toml(AoConfig{}));
  fuzz::write_text(dir + "empty_set", fuzz::join_config_input("", sets));
  fuzz::write_text(dir + "inline", "[sim]\nseed = 3\n[atmosphere]\nr0 = 1e-1\nouter_scale = inf\nvelocity = 5_0\n");
  return n == 2 ? 0 : 1;
}
