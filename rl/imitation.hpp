#pragma once
// Teacher–student training (rl/imitation_config.hpp): behaviour cloning, then DAgger. Torch-free
// interface; the loop is rl/imitation.cpp.
#include <cstdint>
#include <functional>
#include <vector>

#include "envs/vector_env.hpp"
#include "rl/imitation_config.hpp"
#include "rl/ppo.hpp"

namespace sapps {

// The teacher's action for env `env`'s current state (it may look at what the student cannot: the
// true phase, a wavefront sensor), action_dim values written into `action`.
using TeacherLabel = std::function<void(VectorEnv& envs, int env, std::vector<double>& action)>;

// Round 0 rolls out the teacher for clone_steps and fits the actor's mean to its actions (MSE);
// round r = 1 … rounds rolls out for round_steps executing the teacher's action with probability
// teacher_share^r and the student's mean otherwise, labels every visited state with the teacher's
// action, and refits on all data so far. One record per round (epoch = round): data size, the fit's
// last loss, the test episodes; a PPO checkpoint after each (rl/networks.hpp save_as_ppo_checkpoint).
TrainSummary train_imitation(const PpoRun& run, const ImitationConfig& im, VectorEnv& envs, const TeacherLabel& teacher,
                             const Evaluator& evaluate, const EpochSink& on_epoch,
                             const std::function<void(int64_t, int64_t, double)>& progress);

}  // namespace sapps
