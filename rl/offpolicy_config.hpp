#pragma once
// Settings of the off-policy algorithms (SAC, TD3, DDPG; rl/offpolicy.hpp), plain data as
// rl/ppo_config.hpp's: one struct, the [offpolicy] section of a training config (TrainConfig) and the
// algorithms' input (OffPolicyRun). Defaults are CleanRL's.
#include <string>
#include <vector>

namespace sapps {

struct OffPolicyConfig {
  // Networks: MLPs of hidden_layers layers of `hidden` units with `activation` (relu | tanh) after each
  // hidden layer. The actor and each Q network are separate.
  int hidden = 256;
  int hidden_layers = 2;
  std::string activation = "relu";

  double actor_lr = 3e-4;
  double critic_lr = 1e-3;
  double gamma = 0.99;
  double tau = 0.005;                 // Polyak: target ← (1 − τ)·target + τ·online, after each update
  int batch_size = 256;
  int64_t buffer_size = 1'000'000;    // transitions
  int64_t learning_starts = 5000;     // transitions collected with uniform random actions before any update
  int train_frequency = 1;            // vector-env steps between learning phases
  int gradient_steps = 1;             // updates per learning phase

  // Exploration of TD3 and DDPG (SAC samples its own policy): noise added to the actor's action,
  // as a fraction of the action half-range, then clipped to the bounds.
  std::string exploration_noise = "gaussian";  // gaussian | ou (DDPG only)
  double exploration_sigma = 0.1;
  double ou_theta = 0.15;             // x ← x − θ·x + σ·N(0, 1), per env
  bool ou_reset_on_episode_end = true;  // false: never reset (the thesis's old DDPG)

  // TD3
  int policy_delay = 2;               // actor and target updates every policy_delay critic updates
  double target_noise = 0.2;          // target policy smoothing, fraction of the action half-range ...
  double target_noise_clip = 0.5;     // ... clipped to ± this fraction

  // SAC: a = tanh(u)·scale + bias, u ~ N(μ(s), σ(s)²); log σ squashed into [log_std_min, log_std_max].
  bool sac_autotune = true;           // learn α by −log α·(log π + target_entropy)
  double sac_alpha_init = 1.0;        // α at the start (the fixed α when autotune is off)
  double sac_alpha_lr = 1e-3;
  bool sac_target_entropy_auto = true;  // target entropy −action_dim ...
  double sac_target_entropy = 0.0;      // ... else this
  double sac_alpha_floor = 0;         // > 0: α used = max(exp(log α), floor) (the thesis's semi-learned α: 0.4)
  double sac_log_std_min = -5, sac_log_std_max = 2;

  std::vector<int> hidden_sizes() const { return std::vector<int>(size_t(hidden_layers), hidden); }
  double target_entropy(int action_dim) const {
    return sac_target_entropy_auto ? -double(action_dim) : sac_target_entropy;
  }
};

}  // namespace sapps
