// env.kind = ao, its envs: the WSL-AO env behind the reference's frame stack, one AoSystem for all of them.
#include "core/error.hpp"
#include "envs/ao/ao_config_io.hpp"
#include "envs/ao/ao_env.hpp"
#include "envs/ao/frame_stack.hpp"
#include "exp/task_spec.hpp"

namespace sapps {
namespace {

class AoModel : public TaskModel {
 public:
  AoModel(const AoConfig& c, int stack) : system_(std::make_shared<const AoSystem>(c)), stack_(stack) {}
  std::unique_ptr<Env> make_env(int index, uint64_t seed) const override {
    return std::make_unique<FrameStack>(AoEnv::create(system_, index, seed), stack_);
  }
  std::unique_ptr<Env> make_unstacked(int index, uint64_t seed) const override { return AoEnv::create(system_, index, seed); }
  std::shared_ptr<const AoSystem> ao_system() const override { return system_; }

 private:
  std::shared_ptr<const AoSystem> system_;
  int stack_;
};

class AoTask : public TaskSpec {
 public:
  std::string kind() const override { return "ao"; }
  std::unique_ptr<const TaskModel> make_model(const TrainConfig& c) const override {
    return std::make_unique<AoModel>(c.ao, c.env.stack);
  }

  PresetEnvs make_preset_envs(const std::string& name, const std::vector<std::string>& overrides,
                              const std::string& config_dir, int first, int n, int stack) const override {
    const AoConfig c = load_ao_config(name, overrides, config_dir);
    const auto system = std::make_shared<const AoSystem>(c);
    PresetEnvs p;
    for (int i = first; i < first + n; ++i) {
      auto env = AoEnv::create(system, i, uint64_t(c.sim.seed));
      if (stack > 0) {
        p.envs.push_back(std::make_unique<FrameStack>(std::move(env), stack));
      } else {
        p.envs.push_back(std::move(env));
      }
    }
    p.kind = kind();
    p.seed = uint64_t(c.sim.seed);
    p.facts = {{"precision", c.sim.precision}, {"velocity", c.atmosphere.velocity}};
    return p;
  }
  std::vector<GymId> gym_ids() const override { return {{"WslAo-v0", "thesis", 1e-4}}; }
};

}  // namespace

const TaskSpec& ao_task() {
  static const AoTask task;
  return task;
}

}  // namespace sapps
