#pragma once
// Classical WSL-AO controllers. Each drives an AoEnv through one env step at a time, setting the
// mirror directly in metres (not through the RL action mapping).
#include <memory>
#include <string>

#include "envs/ao/ao_env.hpp"

namespace sapps {

class AoController {
 public:
  virtual ~AoController() = default;
  virtual std::string name() const = 0;
  // Starts from a flat mirror (a new screen, a new episode).
  virtual void reset(AoEnv& env) = 0;
  // One env step: computes the mirror and advances the env.
  virtual void step(AoEnv& env, Transition& out) = 0;
  // Iterates on the frozen atmosphere without advancing time (static-screen studies), then measures.
  virtual void converge(AoEnv& env, int iterations, Transition& out) = 0;
};

// "flat" | "shack-hartmann" | "spgd" | "oracle" | "oracle-action"; `seed` feeds the controller's own noise stream.
std::unique_ptr<AoController> make_controller(const std::string& name, const AoSystem& system, uint64_t seed);

}  // namespace sapps
