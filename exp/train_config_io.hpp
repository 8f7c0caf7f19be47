#pragma once
// Reading, checking, writing and documenting TrainConfig. Every key of TrainConfig's own sections
// ([env] [network] [ppo] [regulariser] [sapps] [caps] [lipsnet] [train] [eval]) is described once, in
// the registry table of train_config_io.cpp; the AO env's sections ([sim], [atmosphere], ...) go to
// AoConfig's own registry (envs/ao/ao_config_io.hpp). docs/train-config.md is generated from the table.
//
// Errors are sapps::ConfigError (core/error.hpp) naming the key: unknown keys (with the closest known
// key suggested), wrong types, values out of range, unknown enum values (listing the allowed ones),
// malformed overrides, unknown presets, malformed TOML (key = the file).
#include <string>
#include <vector>

#include "exp/train_config.hpp"

namespace sapps {

// Loads a training configuration:
//  - name_or_file: a preset name relative to config_dir without ".toml" ("mujoco/walker2d/sapps" →
//    config_dir/mujoco/walker2d/sapps.toml; "ao/v50/sapps" → config_dir/ao/v50/experiment.toml, the
//    experiment of every method, with regulariser.kind=sapps applied first), or a path to a .toml file
//    (anything ending in ".toml"), or "" for the struct defaults;
//  - env.preset is taken from the last "env.preset=..." override, else from the file, else the default,
//    and the AO config is loaded from that preset (load_ao_config(preset, {}, config_dir));
//  - then every other key of the file is applied (TrainConfig keys and AO keys);
//  - then the overrides "section.name=value", in order (AO keys via apply_override);
//  - finally validate_train_config().
TrainConfig load_train_config(const std::string& name_or_file, const std::vector<std::string>& overrides,
                              const std::string& config_dir);

// Applies one "section.name=value" assignment, to TrainConfig's own keys or to the AO keys (c.ao).
// Type and range of the key are checked; cross-key checks are left to validate_train_config().
void apply_train_override(TrainConfig& c, const std::string& assignment);

// Range check of every key (TrainConfig's and the AO config's), then the cross-key checks.
void validate_train_config(const TrainConfig& c);

// The whole configuration as TOML, every key including the AO sections; load_train_config() of the
// result gives back the same configuration exactly.
std::string train_config_to_toml(const TrainConfig& c);

// The reference of TrainConfig's own keys as Markdown (docs/train-config.md is this text).
std::string train_config_reference_markdown();

// The training presets of config_dir: the .toml files in its subfolders, as relative paths without
// the extension ("ao/v50/sapps"), sorted, that have a [train] section. The top-level files are AO env
// presets (ao_config_presets); configs/mujoco/<task>.toml are MuJoCo env presets.
std::vector<std::string> train_config_presets(const std::string& config_dir);

// Whether name_or_file is a training preset or a training file (one with a [train] section), by the
// rule of load_train_config: the commands that take an env (sapps env, bench env, baseline, render)
// accept one and use its env.
bool names_training_config(const std::string& name_or_file, const std::string& config_dir);

// TrainConfig's own registry keys in table order ("env.preset", ...); the AO keys are ao_config_keys().
std::vector<std::string> train_config_keys();

}  // namespace sapps
