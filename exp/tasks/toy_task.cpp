// env.kind = toy, its envs: the toy reach task (envs/toy/). This file, toy_config.cpp and its line in
// tasks.def are all that joins the task to sapps.
#include "core/error.hpp"
#include "envs/toy/toy_config_io.hpp"
#include "envs/toy/toy_env.hpp"
#include "exp/task_spec.hpp"

namespace sapps {
namespace {

class ToyModel : public TaskModel {
 public:
  explicit ToyModel(const ToyConfig& c) : config_(c) {}
  std::unique_ptr<Env> make_env(int index, uint64_t seed) const override {
    return std::make_unique<ToyEnv>(config_, index, seed);
  }

 private:
  ToyConfig config_;
};

class ToyTask : public TaskSpec {
 public:
  std::string kind() const override { return "toy"; }
  std::unique_ptr<const TaskModel> make_model(const TrainConfig& c) const override {
    return std::make_unique<ToyModel>(c.tasks.get<ToyConfig>());
  }

  PresetEnvs make_preset_envs(const std::string& name, const std::vector<std::string>& overrides,
                              const std::string& config_dir, int first, int n, int stack) const override {
    if (stack > 0) throw ConfigError("stack", "frame stacking is for the AO env");
    const ToyConfig c = load_toy_config(name, overrides, config_dir);
    PresetEnvs p;
    for (int i = first; i < first + n; ++i) p.envs.push_back(std::make_unique<ToyEnv>(c, i, uint64_t(c.seed)));
    p.kind = kind();
    p.seed = uint64_t(c.seed);
    p.facts = {{"dims", c.dims}};
    return p;
  }
  std::vector<GymId> gym_ids() const override { return {{"ToyReach-v0", "toy/reach", 0.1}}; }
};

}  // namespace

const TaskSpec& toy_task() {
  static const ToyTask task;
  return task;
}

}  // namespace sapps
