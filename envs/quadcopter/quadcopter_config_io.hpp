#pragma once
// Reading, checking, writing and documenting QuadcopterConfig through the config registry
// (core/config_registry.hpp): one [quadcopter] section. Presets live in
// configs/quadcopter/ (`quadcopter/hover`: the thesis simulation; `quadcopter/hover_realistic`).
// docs/quadcopter-config.md is generated from it.
#include <string>
#include <vector>

#include "core/config_registry.hpp"
#include "envs/quadcopter/quadcopter_config.hpp"

namespace sapps {

const ConfigRegistry<QuadcopterConfig>& quadcopter_config_registry();

// name_or_file: a preset of config_dir ("quadcopter/hover" → config_dir/quadcopter/hover.toml) or a
// path ending in ".toml"; then the overrides "quadcopter.key=value"; then validate().
QuadcopterConfig load_quadcopter_config(const std::string& name_or_file, const std::vector<std::string>& overrides,
                                        const std::string& config_dir);

std::string quadcopter_config_to_toml(const QuadcopterConfig& c);
std::string quadcopter_config_reference_markdown();

}  // namespace sapps
