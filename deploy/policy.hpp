#pragma once
// The real-time policy runtime: a deterministic action a = clip(μ(s)) from a `.sapps` file, with no
// LibTorch and no allocation after construction. For an ao policy it keeps the frame stack itself
// (the last `stack` observations and the actions applied, as envs/ao/frame_stack.hpp builds the state),
// so the caller passes each raw observation of the env:
//
//   sapps::Policy policy = sapps::Policy::load("policy.sapps");
//   env.reset(seed, obs, info);  policy.reset();
//   while (...) { policy.act(obs.data(), action.data());  env.step(action, t);  policy.prepare();  obs = t.obs; }
//
// An ao actor's state is mostly known before its observation arrives: the older frames and the whole
// action stack. prepare() computes everything that depends on those alone (the action head, its
// columns of the combiner's first layer, the older frames' columns of the obs head's first layer), so
// that act() does only the newest observation's share, about half the weights: call it in the slack
// after an action is sent. act() calls it itself when it was not called; the actions are the same
// either way, bit for bit.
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
  // The next act()'s work that needs no observation (see above). Idempotent until that act().
  void prepare();

  int obs_dim() const { return obs_dim_; }
  int action_dim() const { return action_dim_; }
  int stack() const { return stack_; }
  // The action box the policy clips to (the env's, as float32).
  const AlignedVector<float>& action_low() const { return low_; }
  const AlignedVector<float>& action_high() const { return high_; }
  int state_dim() const { return int(state_.size()); }
  // Bytes of weight panels the runtime reads per action (float16 layers count 2 bytes a weight).
  size_t weight_bytes() const;
  // The network's input of the last act() (the stacked, normalised state) until prepare() moves it on; for tests.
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
    AlignedVector<uint16_t> halves;  // a float16 layer's panels (then `panels` is empty)
  };
  static Layer pack(const DenseLayer& l);
  // LipsNet: ‖∂f/∂x‖_F of the combiner f at its input, from the masks of its layers' outputs.
  float combiner_jacobian_norm();
  // y = init + W[:, from:to]·x[from:to], no activation: one share of a layer's sum.
  static void partial(const Layer& l, int from, int to, const float* x, const float* init, float* y);
  static void activate(const Layer& l, float* y);
  static void forward(const Layer& l, const float* x, float* y);
  void run(const std::vector<Layer>& layers, const float* x, float* y, size_t first = 0);

  PolicyKind kind_;
  int obs_dim_, action_dim_, stack_;
  float max_action_;
  MeanOffset mean_offset_;
  AlignedVector<float> obs_offset_, obs_scale_, low_, high_;
  std::vector<Layer> trunk_, obs_head_, act_head_, combiner_, k_net_, k_out_;
  // LipsNet: the combiner's weights row-major, each layer's output, W1·W1ᵀ, and F×F work matrices.
  LipsNetKind lipsnet_ = LipsNetKind::none;
  float lipsnet_eps_ = 0, lipsnet_k_ = 0;
  std::vector<AlignedVector<float>> comb_w_, comb_y_;
  AlignedVector<float> gram_, p_, p2_, q_;
  Layer mean_layer_;
  AlignedVector<float> state_, last_action_, ping_, pong_, head_, joined_, features_, mean_;
  // prepare()'s sums (pre-activation): the obs head's first layer without the newest frame, the
  // combiner's first layer over the action features.
  AlignedVector<float> obs_partial_, comb_partial_;
  bool fresh_ = true, prepared_ = false;
};

}  // namespace sapps
