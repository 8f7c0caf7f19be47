#pragma once
// Teacher–student training (train.algorithm = imitation; rl/imitation.hpp): behaviour cloning on a
// teacher's rollouts, then DAgger rounds in which the student acts and the teacher labels the states
// it visits. The student is PPO's actor ([network]); its checkpoint is a PPO checkpoint, so
// `sapps eval`, `sapps export` and `sapps train --init-from` (PPO fine-tuning) read it.
#include <cstdint>
#include <string>

namespace sapps {

struct ImitationConfig {
  std::string teacher = "oracle";    // oracle | shack_hartmann (exp/imitation_teachers.hpp)
  std::string dataset;               // a recorded teacher dataset (rl/teacher_dataset.hpp) fitted in round 0; empty: none
  std::string record;                // write all the data (states, labels) to this dataset file at the end; empty: don't
  int64_t clone_steps = 20'000;      // env steps (all envs) of teacher rollouts before the first fit
  int rounds = 4;                    // DAgger rounds after behaviour cloning
  int64_t round_steps = 20'000;      // env steps per round, labelled by the teacher
  double teacher_share = 0.5;        // round r executes the teacher's action with probability share^r
  int epochs = 8;                    // passes over the aggregated data after each collection
  int batch_size = 256;
  double lr = 1e-3;                  // Adam learning rate of the actor's mean (MSE to the teacher's action)
  // state: the teacher's action on the state, asked before the step; scored: asked again after the
  // step, for the atmosphere the state's action was scored on (Teacher::relabel; the oracle only).
  std::string label = "state";
};

}  // namespace sapps
