// env.kind = quadcopter, its training sections: [quadcopter].
#include "envs/quadcopter/quadcopter_config_io.hpp"
#include "exp/task_config.hpp"

namespace sapps {
namespace {

class QuadcopterTaskConfig : public TaskConfig {
 public:
  std::string kind() const override { return "quadcopter"; }
  std::string doc() const override { return "the hover task (the [quadcopter] section, docs/quadcopter-config.md)"; }
  void add_keys(ConfigRegistry<TrainConfig>& r) const override {
    r.add_nested(quadcopter_config_registry(), [](TrainConfig& c) -> QuadcopterConfig& { return c.quadcopter; });
  }
  void validate(const TrainConfig& c) const override { sapps::validate(c.quadcopter); }
  std::string to_toml(const TrainConfig& c) const override { return quadcopter_config_to_toml(c.quadcopter); }
  Experiment experiment(const TrainConfig& c) const override {
    return {std::string("quadcopter") + (c.quadcopter.realistic.enabled ? " realistic" : "")};
  }
};

}  // namespace

const TaskConfig& quadcopter_task_config() {
  static const QuadcopterTaskConfig config;
  return config;
}

}  // namespace sapps
