#include "exp/train_envs.hpp"

#include "core/error.hpp"
#include "envs/ao_env.hpp"
#include "envs/frame_stack.hpp"
#include "envs/mujoco_env.hpp"
#include "envs/mujoco_model.hpp"
#include "envs/plant_env.hpp"
#include "envs/quadcopter_env.hpp"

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

std::shared_ptr<PlantEnv> open_plant(const TrainConfig::Plant& p) {
  PlantTimeouts t;
  t.hello = p.hello_timeout, t.reset = p.reset_timeout, t.step = p.step_timeout, t.stop = p.stop_timeout;
  PlantLink link = p.command.empty() ? PlantLink::connect(p.host, p.port, p.connect_timeout)
                                     : PlantLink::spawn(split_words(p.command));
  return std::make_shared<PlantEnv>(std::move(link), t);
}

}  // namespace

TrainEnvs::TrainEnvs(const TrainConfig& c) : c_(c) {
  if (c.env.kind == "ao") {
    ao_ = std::make_shared<const AoSystem>(c.ao);
  } else if (c.env.kind == "mujoco") {
    mujoco_ = MujocoModel::load(mujoco_model_path(c.mujoco), c.mujoco.task);
  }
}

std::unique_ptr<Env> TrainEnvs::make(int index, uint64_t seed) const {
  if (ao_) return std::make_unique<FrameStack>(AoEnv::create(ao_, index, seed), c_.env.stack);
  if (mujoco_) return MujocoEnv::create(mujoco_, c_.mujoco, index, seed);
  if (is_plant()) {
    if (!plant_) plant_ = open_plant(c_.plant);
    return std::make_unique<SharedPlant>(plant_);
  }
  QuadcopterConfig q = c_.quadcopter;
  q.sim.seed = static_cast<long long>(seed);  // the run's seed, as the other envs
  return std::make_unique<QuadcopterEnv>(q, index);
}

std::unique_ptr<Env> TrainEnvs::make_unstacked(int index, uint64_t seed) const {
  if (ao_) return AoEnv::create(ao_, index, seed);
  return make(index, seed);
}

std::vector<std::unique_ptr<Env>> TrainEnvs::make_many(int n, uint64_t seed) const {
  if (is_plant() && n > 1)
    throw InputError("a plant is one env: " + std::to_string(n) + " envs asked for (train.envs must be 1)");
  std::vector<std::unique_ptr<Env>> envs;
  for (int i = 0; i < n; ++i) envs.push_back(make(i, seed));
  return envs;
}

int TrainEnvs::stack() const { return ao_ ? c_.env.stack : 0; }
int TrainEnvs::frame_obs_dim() const { return ao_ ? c_.ao.detector.pixels * c_.ao.detector.pixels : 0; }

}  // namespace sapps
