#pragma once
// The actor and critic networks (LibTorch; included only by rl/*.cpp).
//
// AO (R§4.2): the state is [obs frames (stack × obs_dim), action frames (stack × act_dim)]; an
// obs head and an action head (Linear-ReLU-Linear-ReLU, width H each) are concatenated (2H) and a
// combiner (three Linear-ReLU layers of width ⌊2H/3⌋) gives the features. MLP (R§4.3): two
// Linear-activation layers of width H. The actor's mean is max_action·tanh(Linear(features)) (or the
// plain Linear when max_action is 0), plus the state's newest action with network.mean_offset =
// last_action, with a state-independent log σ; the critic is a separate
// network of the same shape with V = Linear(features → 1). LipsNet-G/-L (R§3) wrap the actor's
// combiner: y = tanh(K(x)·f(x)/(‖∂f/∂x‖_F + ε)).
#include <torch/torch.h>

#include "rl/ppo_config.hpp"
#include "rl/relu_jacobian_norm.hpp"

namespace sapps {

// Where the parts of a state vector are: stack > 0 means the AO layout of FrameStack.
struct StateLayout {
  int state_dim = 0;
  int stack = 0, obs_dim = 0, act_dim = 0;  // frames of obs_dim observations and act_dim actions
  int obs_block() const { return stack * obs_dim; }
};

// A stack of Linear layers with one activation after every layer (also the last): the heads,
// combiners and MLP trunks all have this shape.
struct DenseStackImpl : torch::nn::Module {
  DenseStackImpl(const std::vector<int>& sizes, const std::string& activation);
  torch::Tensor forward(torch::Tensor x);
  std::vector<torch::nn::Linear> layers;
  std::string activation;
};
TORCH_MODULE(DenseStack);

// The features of one network (actor or critic trunk).
struct TrunkImpl : torch::nn::Module {
  TrunkImpl(const NetworkConfig& net, const StateLayout& layout, bool lipsnet, const LipsNetConfig& lips, bool global_k);
  // LipsNet: K(x) (B × 1) into *k when given (a value per call, so that shards on two threads can
  // run the same actor at once).
  torch::Tensor forward(const torch::Tensor& state, torch::Tensor* k = nullptr);
  int features() const { return features_; }

  StateLayout layout;
  DenseStack obs_head{nullptr}, act_head{nullptr}, combiner{nullptr}, mlp{nullptr};
  // LipsNet
  bool lipsnet = false, global_k = true;
  double lips_eps = 1e-4;
  torch::Tensor k_param;            // LipsNet-G: K = softplus(k_param)
  DenseStack k_net{nullptr};        // LipsNet-L: hidden Tanh layers ...
  torch::nn::Linear k_out{nullptr}; // ... and a Softplus output
  GramCache combiner_gram;          // the combiner's W1 W1ᵀ, for the passes without gradient
  int features_ = 0;
};
TORCH_MODULE(Trunk);

// ‖∂f/∂x‖_F per sample for a ReLU DenseStack f, in closed form on the active units
// (rl/relu_jacobian_norm.hpp). Differentiable in the weights (the masks are constants).
// With `value`, f(x) of the same pass too.
// With `gram`, W1 W1ᵀ is reused from it while W1 is unchanged (the passes without gradient).
torch::Tensor relu_mlp_jacobian_frobenius(const DenseStack& f, const torch::Tensor& x, torch::Tensor* value = nullptr,
                                          GramCache* gram = nullptr);

struct ActorCriticImpl : torch::nn::Module {
  ActorCriticImpl(const NetworkConfig& net, const RegulariserConfig& reg, const LipsNetConfig& lips,
                  const StateLayout& layout, int action_dim);
  torch::Tensor mean(const torch::Tensor& state, torch::Tensor* k = nullptr);  // μ(s), B × action_dim; LipsNet's K
  torch::Tensor value(const torch::Tensor& state);  // V(s), B
  torch::Tensor std() const { return log_std.exp(); }
  std::vector<torch::Tensor> k_parameters();        // LipsNet's K (own learning rate); empty otherwise
  std::vector<torch::Tensor> other_parameters();
  bool has_mean_offset() const { return last_action_at_ >= 0; }

  NetworkConfig net;
  Trunk actor{nullptr}, critic{nullptr};
  torch::nn::Linear mu{nullptr}, v{nullptr};
  torch::Tensor log_std;
  int last_action_at_ = -1;  // network.mean_offset = last_action: where a_{t−1} is in the state; −1: no offset
};
TORCH_MODULE(ActorCritic);

struct PpoRun;
// The networks of a PPO checkpoint (rl/ppo.cpp), built from `run` and the env's sizes; FileError if
// the file is missing, not a checkpoint, or of other networks.
ActorCritic load_actor_critic(const std::string& path, int state_dim, int action_dim, const PpoRun& run);
// A PPO run's networks for these sizes, initialised as train_ppo initialises them.
ActorCritic make_ppo_model(const PpoRun& run, int state_dim, int action_dim);
// A PPO checkpoint of these networks alone, as `sapps eval`, `export` and `train --init-from` read it:
// a fresh Adam state, no updates, the return statistics at their start (the cloned actor of
// rl/imitation.cpp; not resumable as a PPO run).
void save_as_ppo_checkpoint(ActorCritic& model, const PpoRun& run, int state_dim, int action_dim, int epoch,
                            int64_t steps, const std::string& path);

}  // namespace sapps
