// env.kind = plant, its training checks: the [plant] section is TrainConfig's own (exp/train_config.hpp).
#include "core/error.hpp"
#include "exp/task_config.hpp"

namespace sapps {
namespace {

class PlantTaskConfig : public TaskConfig {
 public:
  std::string kind() const override { return "plant"; }
  std::string doc() const override {
    return "an external plant over the plant protocol (the [plant] section, docs/plant-protocol.md)";
  }
  void validate(const TrainConfig& c) const override {
    if (c.train.envs != 1)
      throw ConfigError("train.envs", "must be 1 with env.kind = plant (one plant, one env), got " + std::to_string(c.train.envs));
    if (c.plant.command.empty() && c.plant.port == 0)
      throw ConfigError("plant.command", "env.kind = plant needs plant.command (a plant to start) or plant.port (one that listens)");
  }
  Experiment experiment(const TrainConfig&) const override { return {"plant"}; }
  bool replayable() const override { return false; }
};

}  // namespace

const TaskConfig& plant_task_config() {
  static const PlantTaskConfig config;
  return config;
}

}  // namespace sapps
