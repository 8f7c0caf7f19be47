#pragma once
// The envs of a training configuration, whatever env.kind names: the WSL-AO env behind a frame stack
// (one AoSystem shared by all of them), a MuJoCo task (one compiled model shared by all of them) or the
// quadcopter hover task, or an external plant (env.kind = plant).
// The expensive part is built once, at construction; make() is cheap. A plant is one env: its link
// opens at the first make() and every make() after it returns a view of the same plant, so training
// and the test episodes between updates share it (and must not step it at the same time).
#include <cstdint>
#include <memory>
#include <vector>

#include "envs/env.hpp"
#include "exp/train_config.hpp"

namespace sapps {

class AoSystem;
class MujocoModel;
class PlantEnv;

class TrainEnvs {
 public:
  explicit TrainEnvs(const TrainConfig& c);
  // Env `index` of a vector env seeded with `seed` (its own random stream).
  std::unique_ptr<Env> make(int index, uint64_t seed) const;
  std::vector<std::unique_ptr<Env>> make_many(int n, uint64_t seed) const;
  // Env `index` without the AO frame stack (a deployed policy stacks the frames itself); the same
  // as make() for the other kinds.
  std::unique_ptr<Env> make_unstacked(int index, uint64_t seed) const;
  // env.kind = plant: the envs are one plant (see above).
  bool is_plant() const { return c_.env.kind == "plant"; }
  // The AO system (env.kind = ao), for the classical controllers; nullptr otherwise.
  const std::shared_ptr<const AoSystem>& ao_system() const { return ao_; }
  // The state layout PPO needs: frames of the stack and observations per frame (0, 0 when not stacked).
  int stack() const;
  int frame_obs_dim() const;

 private:
  TrainConfig c_;
  std::shared_ptr<const AoSystem> ao_;
  std::shared_ptr<const MujocoModel> mujoco_;
  mutable std::shared_ptr<PlantEnv> plant_;  // opened by the first make()
};

}  // namespace sapps
