#pragma once
// A compiled MuJoCo model (mjModel), loaded once, immutable, and shared by every env of a vector env;
// each env owns its mjData.
#include <memory>
#include <string>

#include <mujoco/mujoco.h>

namespace sapps {

class MujocoModel {
 public:
  // Compiles `path` and checks it is a model of `task` (nq, nv, nu and the bodies the task reads).
  // FileError naming the file: missing, unreadable, an MJCF compile error (MuJoCo's message), or the
  // wrong model for the task (what differs). ConfigError for an unknown task.
  static std::shared_ptr<const MujocoModel> load(const std::string& path, const std::string& task);

  ~MujocoModel();
  MujocoModel(const MujocoModel&) = delete;
  MujocoModel& operator=(const MujocoModel&) = delete;

  const mjModel* get() const { return model_; }
  const std::string& path() const { return path_; }
  const std::string& task() const { return task_; }
  // The id of a body the task needs (checked at load).
  int body(const char* name) const;

 private:
  MujocoModel(mjModel* model, std::string path, std::string task);
  mjModel* model_;
  std::string path_, task_;
};

}  // namespace sapps
