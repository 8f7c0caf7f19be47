#include "exp/task_registry.hpp"

#include "core/error.hpp"

namespace sapps {

#define SAPPS_TASK(kind) const TaskSpec& kind##_task();
#include "exp/tasks/tasks.def"
#undef SAPPS_TASK

const std::vector<const TaskSpec*>& task_specs() {
#define SAPPS_TASK(kind) &kind##_task(),
  static const std::vector<const TaskSpec*> specs{
#include "exp/tasks/tasks.def"
  };
#undef SAPPS_TASK
  return specs;
}

const TaskSpec& task_spec(const std::string& kind) {
  for (const TaskSpec* t : task_specs())
    if (t->kind() == kind) return *t;
  throw ConfigError("env.kind", "unknown task \"" + kind + "\"; one of " + task_kind_choices());
}

const TaskSpec& env_preset_task(const std::string& name) {
  const size_t slash = name.find('/');
  if (slash != std::string::npos) {
    for (const TaskSpec* t : task_specs()) {
      if (t->kind() != name.substr(0, slash)) continue;
      if (!t->has_env_presets())
        throw ConfigError(name, "env.kind = " + t->kind() + " has no env presets (it is configured in a training file)");
      return *t;
    }
  }
  return *task_specs().front();
}

std::vector<GymId> gym_ids() {
  std::vector<GymId> ids;
  for (const TaskSpec* t : task_specs())
    for (const GymId& g : t->gym_ids()) ids.push_back(g);
  return ids;
}

}  // namespace sapps
