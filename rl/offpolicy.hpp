#pragma once
// Off-policy actor-critic algorithms over a VectorEnv: SAC (rl/sac.cpp), TD3 (rl/td3.cpp) and
// DDPG (rl/ddpg.cpp), after CleanRL's single-file versions, with the SAPPS and CAPS terms
// available on the actor's deterministic action (the thesis's future work). Torch-free interface:
// exp/ and apps/ include only this.
//
// Unlike the thesis's old SAC/DDPG (docs/reference-code.md R§8), the target networks start as
// copies of the online nets, the TD target bootstraps through truncation but not through
// termination, and SAC's Q is evaluated at the sampled action. The thesis's "semi-learned"
// temperature (α never below a floor, log α itself unclamped) is available as sac_alpha_floor.
//
// Checkpoints: every `checkpoint_every_epochs` epochs and at the end, all networks (online and
// target) and the action bounds are written atomically to out_dir/checkpoint.pt, enough for
// evaluation (load_offpolicy_policy). Exact resume is NOT supported: the replay buffer, the
// optimisers' moments and the random streams are not saved.
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "envs/vector_env.hpp"
#include "rl/offpolicy_config.hpp"
#include "rl/ppo.hpp"
#include "rl/ppo_config.hpp"

namespace sapps {

struct OffPolicyRun {
  OffPolicyConfig offpolicy;

  // Smoothness term added to the actor loss, on the deterministic action of minibatch pairs (s, s′).
  RegulariserConfig regulariser;      // none | sapps | caps
  SappsConfig sapps;
  CapsConfig caps;
  int stack = 0, frame_obs_dim = 0;   // AO frame-stacked state (SAPPS frame_mean distance, CAPS observations noise)

  int64_t total_steps = 0;            // env transitions (vector steps × envs)
  int64_t steps_per_epoch = 0;
  int checkpoint_every_epochs = 10;
  int eval_every_epochs = 1;
  uint64_t seed = 0;
  std::string out_dir;                // "" = no checkpoints (tests)
  std::string config_toml;            // stored in the checkpoint for `sapps eval`
};

using ProgressFn = std::function<void(int64_t steps, int64_t total, double steps_per_s)>;

// Each trains on `envs` (reset and every step happen here). `evaluate` runs at epoch 0 and every
// eval_every_epochs on the deterministic policy: SAC tanh(μ(s))·scale + bias, TD3/DDPG the actor's
// output. Records per epoch: epoch, steps, train_return, the mean losses (loss_q, loss_actor,
// loss_reg; SAC also alpha, loss_alpha, entropy), test metrics, wall_s, steps_per_s.
TrainSummary train_sac(const OffPolicyRun& run, VectorEnv& envs, const Evaluator& evaluate, const EpochSink& on_epoch,
                       const ProgressFn& progress = {});
TrainSummary train_td3(const OffPolicyRun& run, VectorEnv& envs, const Evaluator& evaluate, const EpochSink& on_epoch,
                       const ProgressFn& progress = {});
TrainSummary train_ddpg(const OffPolicyRun& run, VectorEnv& envs, const Evaluator& evaluate, const EpochSink& on_epoch,
                        const ProgressFn& progress = {});

// The deterministic policy of a checkpoint written by any of the three (the algorithm is stored
// in it); `run` gives the network sizes.
std::unique_ptr<PolicyView> load_offpolicy_policy(const std::string& checkpoint_path, int state_dim, int action_dim,
                                                  const OffPolicyRun& run);

}  // namespace sapps
