// env.kind = quadcopter, its envs: the hover task of the thesis (and its realistic variant).
#include "core/error.hpp"
#include "envs/quadcopter/quadcopter_config_io.hpp"
#include "envs/quadcopter/quadcopter_env.hpp"
#include "exp/task_spec.hpp"

namespace sapps {
namespace {

class QuadcopterModel : public TaskModel {
 public:
  explicit QuadcopterModel(const QuadcopterConfig& c) : config_(c) {}
  std::unique_ptr<Env> make_env(int index, uint64_t seed) const override {
    QuadcopterConfig q = config_;
    q.sim.seed = static_cast<long long>(seed);  // the run's seed, as the other envs
    return std::make_unique<QuadcopterEnv>(q, index);
  }

 private:
  QuadcopterConfig config_;
};

class QuadcopterTask : public TaskSpec {
 public:
  std::string kind() const override { return "quadcopter"; }
  std::unique_ptr<const TaskModel> make_model(const TrainConfig& c) const override {
    return std::make_unique<QuadcopterModel>(c.quadcopter);
  }

  PresetEnvs make_preset_envs(const std::string& name, const std::vector<std::string>& overrides,
                              const std::string& config_dir, int first, int n, int stack) const override {
    if (stack > 0) throw ConfigError("stack", "frame stacking is for the AO env");
    const QuadcopterConfig c = load_quadcopter_config(name, overrides, config_dir);
    PresetEnvs p;
    for (int i = first; i < first + n; ++i) p.envs.push_back(std::make_unique<QuadcopterEnv>(c, i));
    p.kind = kind();
    p.seed = uint64_t(c.sim.seed);
    p.facts = {{"realistic", c.realistic.enabled}};
    return p;
  }
  std::vector<GymId> gym_ids() const override {
    return {{"QuadcopterHover-v0", "quadcopter/hover", 0.1}, {"QuadcopterHoverRealistic-v0", "quadcopter/hover_realistic", 0.1}};
  }
};

}  // namespace

const TaskSpec& quadcopter_task() {
  static const QuadcopterTask task;
  return task;
}

}  // namespace sapps
