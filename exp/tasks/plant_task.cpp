// env.kind = plant: an external plant (a real quadcopter) over the plant protocol
// (docs/plant-protocol.md). It is one env: its link opens at the first make_env() and every
// make_env() after it returns a view of the same plant, so training and the test episodes between
// updates share it (and must not step it at the same time).
#include <mutex>

#include "core/error.hpp"
#include "envs/plant/plant_env.hpp"
#include "exp/task_spec.hpp"

namespace sapps {
namespace {

// One plant seen as an Env by the training vector env and by the test episodes in turn.
class SharedPlant : public Env {
 public:
  explicit SharedPlant(std::shared_ptr<PlantEnv> plant) : plant_(std::move(plant)) {}
  const Box& observation_space() const override { return plant_->observation_space(); }
  const Box& action_space() const override { return plant_->action_space(); }
  void reset(std::optional<uint64_t> seed, std::vector<double>& obs, Info& info) override { plant_->reset(seed, obs, info); }
  void step(const std::vector<double>& action, Transition& out) override { plant_->step(action, out); }

 private:
  std::shared_ptr<PlantEnv> plant_;
};

std::vector<std::string> split_words(const std::string& s) {
  std::vector<std::string> words;
  std::string w;
  for (char ch : s + " ") {
    if (ch == ' ' || ch == '\t') {
      if (!w.empty()) words.push_back(w), w.clear();
    } else {
      w += ch;
    }
  }
  return words;
}

class PlantModel : public TaskModel {
 public:
  explicit PlantModel(const TrainConfig::Plant& p) : config_(p) {}
  std::unique_ptr<Env> make_env(int, uint64_t) const override {
    if (!plant_) {
      PlantTimeouts t;
      t.hello = config_.hello_timeout, t.reset = config_.reset_timeout, t.step = config_.step_timeout,
      t.stop = config_.stop_timeout;
      PlantLink link = config_.command.empty() ? PlantLink::connect(config_.host, config_.port, config_.connect_timeout)
                                               : PlantLink::spawn(split_words(config_.command));
      plant_ = std::make_shared<PlantEnv>(std::move(link), t);
    }
    return std::make_unique<SharedPlant>(plant_);
  }
  int max_envs() const override { return 1; }

 private:
  TrainConfig::Plant config_;
  mutable std::shared_ptr<PlantEnv> plant_;  // opened by the first make_env()
};

class PlantTask : public TaskSpec {
 public:
  std::string kind() const override { return "plant"; }
  std::unique_ptr<const TaskModel> make_model(const TrainConfig& c) const override {
    return std::make_unique<PlantModel>(c.plant);
  }
  bool has_env_presets() const override { return false; }
  PresetEnvs make_preset_envs(const std::string& name, const std::vector<std::string>&, const std::string&, int, int,
                              int) const override {
    throw ConfigError(name, "env.kind = plant has no env presets");
  }
};

}  // namespace

const TaskSpec& plant_task() {
  static const PlantTask task;
  return task;
}

}  // namespace sapps
