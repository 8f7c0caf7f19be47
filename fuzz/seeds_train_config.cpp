// Writes the training config fuzzer's starting corpus: every training preset of configs/ as written
// and as train_config_to_toml writes it (AO, MuJoCo, quadcopter, off-policy), an env.kind = plant
// file, and overrides of TrainConfig's keys and of the env's.
#include <fstream>
#include <sstream>

#include "exp/train_config_io.hpp"
#include "fuzz/config_input.hpp"

using namespace sapps;

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const std::string dir = std::string(argv[1]) + "/";
  const std::vector<std::string> sets = {"env.preset=physical", "train.total_steps=20000", "atmosphere.velocity=500",
                                         "regulariser.kind=caps", "network.max_action=0.5"};
  for (const std::string& preset : train_config_presets(SAPPS_CONFIG_DIR)) {
    std::ifstream in(std::string(SAPPS_CONFIG_DIR) + "/" + preset + ".toml");
    std::stringstream text;
    text << in.rdbuf();
    std::string name = preset;
    for (char& ch : name) ch = ch == '/' ? '_' : ch;
    fuzz::write_text(dir + name, text.str());
    fuzz::write_text(dir + name + "_all", train_config_to_toml(load_train_config(preset, {}, SAPPS_CONFIG_DIR)));
    if (preset.starts_with("ao/")) fuzz::write_text(dir + name + "_set", fuzz::join_config_input(text.str(), sets));
  }
  fuzz::write_text(dir + "plant", "[env]\nkind = \"plant\"\n[plant]\ncommand = \"python3 {tools}/plant_bridge.py\"\n[train]\nenvs = 1\n");
  fuzz::write_text(dir + "defaults_set", fuzz::join_config_input("", {"env.kind=quadcopter", "network.kind=mlp", "quadcopter.dt=0.05"}));
  return 0;
}
