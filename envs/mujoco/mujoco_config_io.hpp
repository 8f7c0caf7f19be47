#pragma once
// Reading, checking, writing and documenting MujocoConfig: one [mujoco] section whose keys are the
// struct's members (core/config_registry.hpp). A file's or override's mujoco.task is read first; the
// configuration then starts from that task's Gymnasium v4 defaults (mujoco_defaults), and the
// file's other keys and the overrides apply on top. docs/mujoco-config.md is generated from it.
#include <string>
#include <vector>

#include "core/config_registry.hpp"
#include "envs/mujoco/mujoco_config.hpp"

namespace sapps {

const ConfigRegistry<MujocoConfig>& mujoco_config_registry();

// name_or_file: a preset of config_dir ("mujoco/halfcheetah" → config_dir/mujoco/halfcheetah.toml) or
// a path ending in ".toml"; then the overrides "mujoco.key=value"; then the checks.
MujocoConfig load_mujoco_config(const std::string& name_or_file, const std::vector<std::string>& overrides,
                                const std::string& config_dir);

// Ranges of every key, then validate() (task name, empty health ranges).
void validate_mujoco_config(const MujocoConfig& c);

std::string mujoco_config_to_toml(const MujocoConfig& c);
std::string mujoco_config_reference_markdown();

}  // namespace sapps
