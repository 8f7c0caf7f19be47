#pragma once
// Stochastic parallel gradient descent (Vorontsov): the classic model-free WSL-AO optimiser. It sees
// only a scalar metric J from the sensor (here the fibre-coupled power, what a photodiode behind the
// fibre reads). Each iteration perturbs all mode commands by ±δ at random, measures J(u+δ) and
// J(u−δ) on the frozen atmosphere, and moves u ← u + γ·(J₊ − J₋)·δ. Commands are in units of
// the env's action, mapped to the mirror by the env's own action mapping and clipped to its box.
#include <vector>

#include "control/controller.hpp"
#include "core/rng.hpp"

namespace sapps {

class SpgdController : public AoController {
 public:
  SpgdController(const AoSystem& system, uint64_t seed);
  std::string name() const override { return "spgd"; }
  void reset(AoEnv& env) override;
  void step(AoEnv& env, Transition& out) override;
  void converge(AoEnv& env, int iterations, Transition& out) override;
  const std::vector<double>& commands() const { return u_; }

 private:
  void iterate(AoEnv& env, int iterations);
  double metric(AoEnv& env, const std::vector<double>& u);
  const AoSystem& system_;
  Rng rng_;
  std::vector<double> u_, act_;
  Transition scratch_;
};

}  // namespace sapps
