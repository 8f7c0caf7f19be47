#pragma once
// Teacher–student training (rl/imitation_config.hpp): behaviour cloning, then DAgger. Torch-free
// interface; the loop is rl/imitation.cpp.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "envs/vector_env.hpp"
#include "rl/imitation_config.hpp"
#include "rl/ppo.hpp"
#include "rl/teacher_dataset.hpp"

namespace sapps {

// A privileged teacher: it may look at what the student cannot (the true phase, a wavefront sensor).
class Teacher {
 public:
  virtual ~Teacher() = default;
  virtual std::string name() const = 0;
  // The teacher's action for env `env`'s current state, action_dim values into `action`; asked once
  // per env per step, before the step (a teacher with memory advances it here).
  virtual void label(VectorEnv& envs, int env, std::vector<double>& action) = 0;
  // imitation.label = scored: asked after the step (episode not ended) for the action that would have
  // been best on the atmosphere the step was scored on; it replaces the label asked before it.
  virtual bool can_relabel() const { return false; }
  virtual void relabel(VectorEnv& envs, int env, std::vector<double>& action) { label(envs, env, action); }
  // Env `env`'s episode ended and the env was reset: a teacher with memory starts over.
  virtual void episode_ended(int env) { (void)env; }
};

// Round 0 fits the actor's mean (MSE) to `offline` (rows of a recorded dataset, may be empty) and to
// clone_steps of the teacher's own rollouts; round r = 1 … rounds rolls out for round_steps executing
// the teacher's action with probability teacher_share^r and the student's mean otherwise, labels
// every visited state with the teacher's action, and refits on all data so far. One record per round
// (epoch = round): data size, the fit's last loss, the test episodes; a PPO checkpoint after each
// (rl/networks.hpp save_as_ppo_checkpoint). `recorded`, if given, receives all the data at the end.
TrainSummary train_imitation(const PpoRun& run, const ImitationConfig& im, VectorEnv& envs, Teacher& teacher,
                             const TeacherDataset& offline, const Evaluator& evaluate, const EpochSink& on_epoch,
                             const std::function<void(int64_t, int64_t, double)>& progress,
                             TeacherDataset* recorded = nullptr);

}  // namespace sapps
