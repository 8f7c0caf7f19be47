#include "exp/imitation_teachers.hpp"

#include "control/oracle_controller.hpp"
#include "control/shack_hartmann_controller.hpp"
#include "core/error.hpp"
#include "envs/ao/ao_env.hpp"
#include "envs/ao/frame_stack.hpp"

namespace sapps {

namespace {

const AoEnv& ao_env(VectorEnv& v, int i) { return dynamic_cast<const AoEnv&>(dynamic_cast<FrameStack&>(v.env(i)).inner()); }

class OracleTeacher : public Teacher {
 public:
  explicit OracleTeacher(const AoSystem& system) : oracle_(system, true) {}
  std::string name() const override { return "oracle"; }
  void label(VectorEnv& envs, int env, std::vector<double>& action) override { action = oracle_.action_for(ao_env(envs, env)); }
  // After the step the env's screen is the one its action was scored on: the oracle's own timing
  // (OracleController::step projects after advancing), where label() sees the screen a Δt before.
  bool can_relabel() const override { return true; }

 private:
  OracleController oracle_;  // stateless between calls: one serves every env
};

// One integrator per env: its commands carry over from step to step as in the closed loop
// (evaluate_controller), looking through its own mirror, so the student's actions do not change them.
class ShackHartmannTeacher : public Teacher {
 public:
  ShackHartmannTeacher(const AoSystem& system, int envs, uint64_t seed) : system_(system) {
    for (int i = 0; i < envs; ++i) loops_.push_back(std::make_unique<ShackHartmannController>(system, seed + uint64_t(i)));
  }
  std::string name() const override { return "shack-hartmann"; }
  void label(VectorEnv& envs, int env, std::vector<double>& action) override {
    const std::vector<double>& commands = loops_.at(size_t(env))->next_commands(ao_env(envs, env));
    action.resize(size_t(system_.action_dim()));
    system_.action_from_actuators(commands.data(), action.data());
  }
  void episode_ended(int env) override { loops_.at(size_t(env))->restart(); }

 private:
  const AoSystem& system_;
  std::vector<std::unique_ptr<ShackHartmannController>> loops_;
};

}  // namespace

std::unique_ptr<Teacher> make_ao_teacher(const std::string& name, const AoSystem& system, int envs, uint64_t seed) {
  if (name == "oracle") return std::make_unique<OracleTeacher>(system);
  if (name == "shack_hartmann") {
    if (!system.modal_dm()) throw ConfigError("imitation.teacher", "shack_hartmann needs a modal mirror (dm.kind = modal)");
    return std::make_unique<ShackHartmannTeacher>(system, envs, seed);
  }
  throw ConfigError("imitation.teacher", "unknown teacher '" + name + "' (oracle | shack_hartmann)");
}

}  // namespace sapps
