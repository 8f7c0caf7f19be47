// env.kind = toy, its training sections: [toy], kept in TrainConfig::tasks (TrainConfig does not name it).
#include "envs/toy/toy_config_io.hpp"
#include "exp/task_config.hpp"

namespace sapps {
namespace {

class ToyTaskConfig : public TaskConfig {
 public:
  std::string kind() const override { return "toy"; }
  std::string doc() const override { return "the toy reach task (the [toy] section, envs/toy/toy_env.hpp)"; }
  void add_keys(ConfigRegistry<TrainConfig>& r) const override {
    r.add_nested(toy_config_registry(), [](TrainConfig& c) -> ToyConfig& { return c.tasks.get<ToyConfig>(); });
  }
  void validate(const TrainConfig& c) const override { toy_config_registry().check_ranges(c.tasks.get<ToyConfig>()); }
  std::string to_toml(const TrainConfig& c) const override { return toy_config_to_toml(c.tasks.get<ToyConfig>()); }
};

}  // namespace

const TaskConfig& toy_task_config() {
  static const ToyTaskConfig config;
  return config;
}

}  // namespace sapps
