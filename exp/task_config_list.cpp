#include "core/error.hpp"
#include "exp/task_config.hpp"

namespace sapps {

#define SAPPS_TASK(kind) const TaskConfig& kind##_task_config();
#include "exp/tasks/tasks.def"
#undef SAPPS_TASK

const std::vector<const TaskConfig*>& task_configs() {
#define SAPPS_TASK(kind) &kind##_task_config(),
  static const std::vector<const TaskConfig*> configs{
#include "exp/tasks/tasks.def"
  };
#undef SAPPS_TASK
  return configs;
}

const TaskConfig& task_config(const std::string& kind) {
  for (const TaskConfig* t : task_configs())
    if (t->kind() == kind) return *t;
  throw ConfigError("env.kind", "unknown task \"" + kind + "\"; one of " + task_kind_choices());
}

std::string task_kind_choices() {
  std::string s;
  for (const TaskConfig* t : task_configs()) {
    if (!s.empty()) s += '|';
    s += t->kind();
  }
  return s;
}

std::string task_kind_doc() {
  std::string s;
  for (const TaskConfig* t : task_configs()) {
    if (!s.empty()) s += "; ";
    s += t->kind() + ": " + t->doc();
  }
  return s;
}

}  // namespace sapps
