// env.kind = mujoco, its training sections: [mujoco], starting from mujoco.task's Gymnasium v4 defaults.
#include "envs/mujoco/mujoco_config_io.hpp"
#include "exp/task_config.hpp"

namespace sapps {
namespace {

class MujocoTaskConfig : public TaskConfig {
 public:
  std::string kind() const override { return "mujoco"; }
  std::string doc() const override { return "a MuJoCo task (the [mujoco] section, docs/mujoco-config.md)"; }
  void add_keys(ConfigRegistry<TrainConfig>& r) const override {
    r.add_nested(mujoco_config_registry(), [](TrainConfig& c) -> MujocoConfig& { return c.mujoco; });
  }
  std::vector<std::string> first_keys() const override { return {"mujoco.task"}; }
  void start(const TrainConfig& first, TrainConfig& c, const std::string&) const override {
    c.mujoco = mujoco_defaults(first.mujoco.task);
  }
  void validate(const TrainConfig& c) const override { validate_mujoco_config(c.mujoco); }
  std::string to_toml(const TrainConfig& c) const override { return mujoco_config_to_toml(c.mujoco); }
  Experiment experiment(const TrainConfig& c) const override { return {"mujoco " + c.mujoco.task}; }
};

}  // namespace

const TaskConfig& mujoco_task_config() {
  static const MujocoTaskConfig config;
  return config;
}

}  // namespace sapps
