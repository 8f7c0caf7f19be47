#include "envs/mujoco/mujoco_model.hpp"

#include <fstream>
#include <vector>

#include "core/error.hpp"

namespace sapps {
namespace {

struct TaskShape {
  int nq, nv, nu;
  std::vector<const char*> bodies;  // read by the task, or telling it apart from same-sized models
};

TaskShape task_shape(const std::string& task) {
  if (task == "halfcheetah") return {9, 9, 6, {"torso", "bthigh", "ffoot"}};
  if (task == "walker2d") return {9, 9, 6, {"torso", "foot", "foot_left"}};
  if (task == "hopper") return {6, 6, 3, {"torso", "foot"}};
  if (task == "ant") return {15, 14, 8, {"torso", "aux_1", "aux_4"}};
  if (task == "swimmer") return {5, 5, 2, {"torso", "mid", "back"}};
  if (task == "reacher") return {4, 4, 2, {"fingertip", "target"}};
  throw ConfigError("task", "no MuJoCo task '" + task + "'");
}

}  // namespace

std::shared_ptr<const MujocoModel> MujocoModel::load(const std::string& path, const std::string& task) {
  const TaskShape shape = task_shape(task);
  // MuJoCo's own message for a missing file is vague; say which one.
  if (!std::ifstream(path)) throw FileError("MuJoCo model '" + path + "': cannot open the file");
  char error[1000] = "";
  mjModel* m = mj_loadXML(path.c_str(), nullptr, error, sizeof error);
  if (!m) throw FileError("MuJoCo model '" + path + "': " + error);
  std::shared_ptr<const MujocoModel> model(new MujocoModel(m, path, task));
  std::string differs;
  auto check = [&](const char* what, int got, int want) {
    if (got != want) differs += std::string(differs.empty() ? "" : ", ") + what + " = " + std::to_string(got) +
                                " (expected " + std::to_string(want) + ")";
  };
  check("nq", m->nq, shape.nq);
  check("nv", m->nv, shape.nv);
  check("nu", m->nu, shape.nu);
  for (const char* b : shape.bodies)
    if (mj_name2id(m, mjOBJ_BODY, b) < 0) differs += std::string(differs.empty() ? "" : ", ") + "no body '" + b + "'";
  if (!differs.empty()) throw FileError("MuJoCo model '" + path + "' is not a " + task + " model: " + differs);
  return model;
}

MujocoModel::MujocoModel(mjModel* model, std::string path, std::string task)
    : model_(model), path_(std::move(path)), task_(std::move(task)) {}

MujocoModel::~MujocoModel() { mj_deleteModel(model_); }

int MujocoModel::body(const char* name) const {
  const int id = mj_name2id(model_, mjOBJ_BODY, name);
  if (id < 0) throw FileError("MuJoCo model '" + path_ + "' has no body '" + name + "'");
  return id;
}

}  // namespace sapps
