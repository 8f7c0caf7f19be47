#pragma once
// The oracle: it sees the true atmospheric phase of the coming step and sets the mirror to the
// least-squares projection of its conjugate onto the mirror's modes over the aperture (piston
// included). Physically unrealisable; it bounds what this mirror can correct. Through the action
// space ("oracle-action") the same mirror is asked for by an RL action (AoSystem::action_from_actuators):
// the bound of a controller that acts as the RL policies do, and the label of a teacher.
#include <vector>

#include "control/controller.hpp"

namespace sapps {

class OracleController : public AoController {
 public:
  explicit OracleController(const AoSystem& system, bool through_action_space = false);
  std::string name() const override { return through_action_space_ ? "oracle-action" : "oracle"; }
  void reset(AoEnv&) override {}
  void step(AoEnv& env, Transition& out) override;
  void converge(AoEnv& env, int iterations, Transition& out) override;
  const std::vector<double>& commands() const { return commands_; }
  // The teacher's action for the env's atmosphere now (the projection of its current screen, heard
  // through the action space), without stepping the env.
  const std::vector<double>& action_for(const AoEnv& env);

 private:
  void project(const AoEnv& env);
  // The mirror measured: the commands, or what their action gives through the action space.
  const std::vector<double>& mirror();
  const AoSystem& system_;
  bool through_action_space_;
  std::vector<double> action_, mapped_;
  std::vector<int> pixels_;          // aperture pixels
  std::vector<double> projector_;    // modes x aperture pixels: metres of surface per radian
  std::vector<double> commands_, screen_;
};

}  // namespace sapps
