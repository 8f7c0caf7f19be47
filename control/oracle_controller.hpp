#pragma once
// The oracle: it sees the true atmospheric phase of the coming step and sets the mirror to the
// least-squares projection of its conjugate onto the mirror's modes over the aperture (piston
// included). Physically unrealisable; it bounds what this mirror can correct.
#include <vector>

#include "control/controller.hpp"

namespace sapps {

class OracleController : public AoController {
 public:
  explicit OracleController(const AoSystem& system);
  std::string name() const override { return "oracle"; }
  void reset(AoEnv&) override {}
  void step(AoEnv& env, Transition& out) override;
  void converge(AoEnv& env, int iterations, Transition& out) override;
  const std::vector<double>& commands() const { return commands_; }

 private:
  void project(AoEnv& env);
  const AoSystem& system_;
  std::vector<int> pixels_;          // aperture pixels
  std::vector<double> projector_;    // modes x aperture pixels: metres of surface per radian
  std::vector<double> commands_, screen_;
};

}  // namespace sapps
