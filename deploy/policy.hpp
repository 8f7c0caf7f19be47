#pragma once
// The real-time policy runtime: a deterministic action a = clip(μ(s)) from a `.sapps` file, with no
// LibTorch and no allocation after construction. For an ao policy it keeps the frame stack itself
// (the last `stack` observations and the actions applied, as envs/frame_stack.hpp builds the state),
// so the caller passes each raw observation of the env:
//
//   sapps::Policy policy = sapps::Policy::load("policy.sapps");
//   env.reset(seed, obs, info);  policy.reset();
//   while (...) { policy.act(obs.data(), action.data());  env.step(action, t);  obs = t.obs; }
//
// One Policy is one controller: not for concurrent use (each thread its own copy).
#include <string>
#include <vector>

#include "core/aligned.hpp"
#include "deploy/policy_model.hpp"

namespace sapps {

class Policy {
 public:
  explicit Policy(const PolicyModel& model);
  static Policy load(const std::string& path) { return Policy(read_policy_file(path)); }

  // A new episode: the next act() starts the stack afresh (zero frames, its observation last).
  void reset();
  // obs: the env's newest observation (obs_dim values); action: action_dim values, μ clipped to the
  // env's box. The applied action becomes the newest action frame of the next state.
  void act(const double* obs, double* action);

  int obs_dim() const { return obs_dim_; }
  int action_dim() const { return action_dim_; }
  int stack() const { return stack_; }
  int state_dim() const { return int(state_.size()); }
  // The network's input of the last act() (the stacked, normalised state), for tests.
  const AlignedVector<float>& state() const { return state_; }
  // μ of the last act() before the clip.
  const AlignedVector<float>& mean() const { return mean_; }

 private:
  // Weights repacked in panels of up to 64 outputs: for each panel, all inputs' 64 weights in a row,
  // so one broadcast input feeds eight independent 8-wide FMAs.
  struct Layer {
    int in = 0, out = 0, padded = 0;  // padded: out rounded up to 8
    Activation activation = Activation::none;
    AlignedVector<float> panels, bias;
  };
  static Layer pack(const DenseLayer& l);
  // LipsNet: ‖∂f/∂x‖_F of the combiner f at its input, from the masks of its layers' outputs.
  float combiner_jacobian_norm();
  static void forward(const Layer& l, const float* x, float* y);
  void run(const std::vector<Layer>& layers, const float* x, float* y);

  PolicyKind kind_;
  int obs_dim_, action_dim_, stack_;
  float max_action_;
  AlignedVector<float> obs_offset_, obs_scale_, low_, high_;
  std::vector<Layer> trunk_, obs_head_, act_head_, combiner_, k_net_, k_out_;
  // LipsNet: the combiner's weights row-major, each layer's output, W1·W1ᵀ, and F×F work matrices.
  LipsNetKind lipsnet_ = LipsNetKind::none;
  float lipsnet_eps_ = 0, lipsnet_k_ = 0;
  std::vector<AlignedVector<float>> comb_w_, comb_y_;
  AlignedVector<float> gram_, p_, p2_, q_;
  Layer mean_layer_;
  AlignedVector<float> state_, last_action_, ping_, pong_, head_, joined_, features_, mean_;
  bool fresh_ = true;
};

}  // namespace sapps
