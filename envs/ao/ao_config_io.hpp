#pragma once
// Reading, checking, writing and documenting AoConfig. Every key of AoConfig is described once, in
// the registry table of ao_config_io.cpp (name "section.name", type, allowed range, one-line doc,
// accessor); loading, overrides, validation, TOML output and docs/config.md are all driven by it.
//
// Errors are sapps::ConfigError (core/error.hpp) naming the key: unknown keys (with the closest
// known key suggested), wrong types, values out of range, malformed overrides, unknown presets and
// malformed TOML (key = the file, message with line and column).
#include <string>
#include <variant>
#include <vector>

#include "core/config_registry.hpp"
#include "envs/ao/ao_config.hpp"

namespace sapps {

// Loads a configuration:
//  - name_or_file: a preset name ("thesis", "physical": config_dir/NAME.toml), or a path to a
//    .toml file (anything that ends in ".toml": core/preset_file.hpp), or "" for the struct defaults;
//  - every key in the file must be a registry key of the right type and in range; keys the file
//    leaves out keep the struct defaults;
//  - then the overrides "section.name=value" are applied in order (apply_override);
//  - finally validate_ao_config() runs the range and cross-key checks on the result.
// Throws ConfigError, also for a .toml path that does not exist (key = the path).
AoConfig load_ao_config(const std::string& name_or_file, const std::vector<std::string>& overrides,
                        const std::string& config_dir);

// Applies one "section.name=value" assignment. The value is parsed per the key's type: true/false,
// decimal integers, floats (1e-4, 0.5, 3), strings with or without surrounding quotes. The key's
// own type and range are checked; cross-key checks are left to validate_ao_config().
void apply_override(AoConfig& config, const std::string& assignment);

// One value already read from a file, checked as a file's value is (unknown key with a suggestion,
// type, range); `where` is appended to error messages (" (at file:3:5)"). For readers of files that
// hold AoConfig's sections among their own (exp/train_config_io.cpp).
using AoConfigValue = ConfigValue;
void apply_ao_config_value(AoConfig& config, const std::string& key, const AoConfigValue& value,
                           const std::string& where);

// Range check of every key, then the cross-key checks (those the physics really needs).
void validate_ao_config(const AoConfig& config);

// The whole configuration as TOML, every key, one [section] per struct; load_ao_config() of the
// result gives back the same configuration exactly (doubles are written in shortest round-trip form).
std::string ao_config_to_toml(const AoConfig& config);

// The reference of every key as Markdown (docs/config.md is this text): key | type | default |
// allowed | meaning.
std::string ao_config_reference_markdown();

// One value as text, for logging: 0.1, 240, true, dynamic (strings unquoted). Unknown key → ConfigError.
std::string ao_config_value_string(const AoConfig& config, const std::string& key);

// All registry keys in table order ("sim.precision", ...).
std::vector<std::string> ao_config_keys();

// The keys whose values differ between a and b, in table order.
std::vector<std::string> ao_config_differences(const AoConfig& a, const AoConfig& b);

// The registry itself, for configs that hold an AoConfig among their own keys (add_nested).
const ConfigRegistry<AoConfig>& ao_config_registry();

// The preset names available in config_dir (its .toml files without the extension), sorted.
std::vector<std::string> ao_config_presets(const std::string& config_dir);

}  // namespace sapps
