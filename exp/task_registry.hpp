#pragma once
// The tasks of exp/tasks/tasks.def and the lookups every caller shares (their configuration parts:
// exp/task_config.hpp).
#include <string>
#include <vector>

#include "exp/task_config.hpp"
#include "exp/task_spec.hpp"

namespace sapps {

// Every task, in tasks.def order.
const std::vector<const TaskSpec*>& task_specs();

// The task of env.kind = `kind`; ConfigError naming env.kind and the known kinds otherwise.
const TaskSpec& task_spec(const std::string& kind);

// The task an env preset name belongs to: "<kind>/…" names that kind's, any other name the first
// task's (the AO env: thesis, physical, a .toml file). A kind without env presets (plant) is a
// ConfigError naming the name.
const TaskSpec& env_preset_task(const std::string& name);

// Every Gymnasium id of every task.
std::vector<GymId> gym_ids();

}  // namespace sapps
