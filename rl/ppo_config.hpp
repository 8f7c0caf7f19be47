#pragma once
// Settings of PPO and of the smoothness terms it adds (plain data, no LibTorch). Defaults are the
// thesis's 50 m/s AO experiment (docs/reference-code.md R§5.2); configs/ao/*.toml set the others.
#include <cstdint>
#include <string>

namespace sapps {

// The actor/critic networks.
struct NetworkConfig {
  std::string kind = "ao";            // ao: obs/action encoders + combiner (R§4.2); mlp: [H, H] (R§4.3)
  int hidden = 320;                   // H
  std::string activation = "tanh";    // mlp only: tanh | relu
  double max_action = 10.0;           // ao: mean = max_action·tanh(·); mlp: unbounded mean when 0
  double log_std_init = -0.5;         // state-independent log σ
  double last_layer_scale = 0.01;     // the mean layer's weights are multiplied by this after orthogonal init
  // ao only. last_action: μ = a_{t−1} + (the mean above), a_{t−1} the newest action of the state's
  // history — an integrator, as the Shack–Hartmann loop: the network learns the correction, not the
  // mirror's whole shape. none: the mean above.
  std::string mean_offset = "none";
};

// PPO (R§5.1). Gradient steps per collect = repeat_per_collect × minibatches.
struct PpoConfig {
  double lr = 1e-6;
  double value_lr = 0;                // the critic's own Adam learning rate; 0 = lr (one group, the reference AO/MJ)
  bool lr_decay = false;              // linear decay to 0 over the run, stepped once per collect
  double gamma = 0.95;
  double gae_lambda = 0.95;
  bool bootstrap_truncated = true;    // a time-limit end bootstraps from V(s′); false: it ends the return (QC reference)
  double clip = 0.05;                 // policy ratio clip ε, also the value clip
  bool value_clip = true;
  bool norm_adv = true;               // per-minibatch advantage normalisation
  bool recompute_adv = true;          // recompute GAE with the current critic at every repeat after the first
  bool rew_norm = true;               // value targets scaled by the running std of the returns
  double vf_coef = 0.25;
  double ent_coef = 0.01;
  double max_grad_norm = 0.5;         // global gradient norm clip over actor and critic; 0 = off
  int steps_per_collect = 400;
  int repeat_per_collect = 20;
  int batch_size = 128;
  std::string action_bound_method = "clip";  // clip: the env receives clip(sample, low, high) (the reference); none
  // Fine-tuning a cloned actor (train --init-from): its σ was never trained and its critic never
  // fitted. reset_log_std: log σ starts at network.log_std_init, not at the checkpoint's.
  // critic_warmup_steps: until the run has collected more env steps than this, only the critic
  // learns (the actor's clip, entropy and smoothness terms are left out of the loss).
  bool reset_log_std = false;
  int64_t critic_warmup_steps = 0;
};

// Which smoothness term is added to every minibatch loss.
struct RegulariserConfig {
  std::string kind = "none";          // none | sapps | caps | lipsnet_g | lipsnet_l
};

// SAPPS, thesis Eq. 3.10: λ·mean |ln(c_hm (‖μ(s′)−μ(s)‖+ε1)/(‖s′−s‖+ε2))| (R§1).
struct SappsConfig {
  double lambda = 0.075;              // λ_P
  double c_hm = 3.0;
  double eta = 1e-12;                 // ε scale
  std::string epsilon = "half_normal";      // half_normal: ε = η|N(0,1)| per element and call (the reference); constant: ε = η
  std::string distance = "frame_mean";      // frame_mean: mean over the stacked observation frames of per-frame L2 (reference AO); full: L2 of the whole state
};

// CAPS: λ_T‖μ(s′)−μ(s)‖ + λ_S‖μ(s)−μ(s̄)‖, s̄ ~ N(s, σ²) (R§2).
struct CapsConfig {
  double lambda_t = 0.5;
  double lambda_s = 0.05;
  double sigma = 100.0;               // a standard deviation, in observation units
  std::string noise_on = "observations";    // observations: the stacked observation block only (reference AO); state: everything
};

// LipsNet-G / LipsNet-L on the actor's combiner (R§3).
struct LipsNetConfig {
  double k_init = 0.3;                // pre-softplus initial value (G); bias offset of the K-net's output (L)
  double lambda = 1e-7;               // weight of mean(K²)
  double eps = 1e-4;
  double lr_k = 1e-7;                 // learning rate of K (its own Adam parameter group)
  int k_hidden = 192;                 // LipsNet-L: K-net sizes [2H, k_hidden, k_hidden/2, 1]
  bool apply_k_regulariser = true;    // false reproduces the reference, where λK² never reached the gradient
};

}  // namespace sapps
