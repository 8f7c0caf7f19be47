#pragma once
// Reading, checking and writing ToyConfig through the config registry: one [toy] section
// (core/config_registry.hpp). Presets: configs/toy/*.toml without [train].
#include <string>
#include <vector>

#include "core/config_registry.hpp"
#include "envs/toy/toy_config.hpp"

namespace sapps {

const ConfigRegistry<ToyConfig>& toy_config_registry();

// name_or_file: a preset of config_dir ("toy/reach") or a path ending in ".toml"; then the overrides
// "toy.key=value"; then the range checks.
ToyConfig load_toy_config(const std::string& name_or_file, const std::vector<std::string>& overrides,
                          const std::string& config_dir);

std::string toy_config_to_toml(const ToyConfig& c);

}  // namespace sapps
