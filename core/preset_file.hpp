#pragma once
// What a --config (or env.preset) value names, one rule for every config kind and every command:
// a value ending in ".toml" is a file path (relative to the working directory); anything else is a
// preset, the file <config_dir>/<name>.toml ("thesis", "mujoco/hopper", "ao/v50/sapps" — the last
// also through its experiment file, exp/train_config_io.hpp). Loaders check that the file exists and
// say "no such config file" for a path, "unknown ... preset" with the list for a name.
#include <filesystem>
#include <string>

namespace sapps {

inline bool is_config_path(const std::string& name_or_file) {
  return name_or_file.size() > 5 && name_or_file.ends_with(".toml");
}

inline std::string preset_file(const std::string& name_or_file, const std::string& config_dir) {
  if (is_config_path(name_or_file)) return name_or_file;
  return (std::filesystem::path(config_dir) / (name_or_file + ".toml")).string();
}

}  // namespace sapps
