#pragma once
#include "control/controller.hpp"

namespace sapps {

// The uncorrected baseline: the mirror stays flat (the reference's SH_operation = 1).
class FlatMirrorController : public AoController {
 public:
  std::string name() const override { return "flat"; }
  void reset(AoEnv&) override {}
  void step(AoEnv& env, Transition& out) override { env.step_flat(out); }
  void converge(AoEnv& env, int, Transition& out) override { env.measure_now(nullptr, out); }
};

}  // namespace sapps
