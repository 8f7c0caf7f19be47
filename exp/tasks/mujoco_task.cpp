// env.kind = mujoco, its envs: a MuJoCo task (Gymnasium's v4 locomotion tasks), one compiled model for all envs.
#include "core/error.hpp"
#include "envs/mujoco/mujoco_config_io.hpp"
#include "envs/mujoco/mujoco_env.hpp"
#include "envs/mujoco/mujoco_model.hpp"
#include "exp/task_spec.hpp"

namespace sapps {
namespace {

class MujocoTaskModel : public TaskModel {
 public:
  explicit MujocoTaskModel(const MujocoConfig& c) : config_(c), model_(MujocoModel::load(mujoco_model_path(c), c.task)) {}
  std::unique_ptr<Env> make_env(int index, uint64_t seed) const override {
    return MujocoEnv::create(model_, config_, index, seed);
  }

 private:
  MujocoConfig config_;
  std::shared_ptr<const MujocoModel> model_;
};

void refuse_stack(int stack) {
  if (stack > 0) throw ConfigError("stack", "frame stacking is for the AO env");
}

class MujocoTask : public TaskSpec {
 public:
  std::string kind() const override { return "mujoco"; }
  std::unique_ptr<const TaskModel> make_model(const TrainConfig& c) const override {
    return std::make_unique<MujocoTaskModel>(c.mujoco);
  }

  PresetEnvs make_preset_envs(const std::string& name, const std::vector<std::string>& overrides,
                              const std::string& config_dir, int first, int n, int stack) const override {
    refuse_stack(stack);
    const MujocoConfig c = load_mujoco_config(name, overrides, config_dir);
    const std::shared_ptr<const MujocoModel> model = MujocoModel::load(mujoco_model_path(c), c.task);
    PresetEnvs p;
    for (int i = first; i < first + n; ++i) p.envs.push_back(MujocoEnv::create(model, c, i, 0));
    p.kind = kind();
    p.facts = {{"task", c.task}};
    return p;
  }
  std::vector<GymId> gym_ids() const override {
    return {{"HalfCheetah-v4", "mujoco/halfcheetah", 0.05}, {"Walker2d-v4", "mujoco/walker2d", 0.008},
            {"Hopper-v4", "mujoco/hopper", 0.008},          {"Ant-v4", "mujoco/ant", 0.05},
            {"Swimmer-v4", "mujoco/swimmer", 0.04},         {"Reacher-v4", "mujoco/reacher", 0.02}};
  }
};

}  // namespace

const TaskSpec& mujoco_task() {
  static const MujocoTask task;
  return task;
}

}  // namespace sapps
