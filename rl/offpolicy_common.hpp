#pragma once
// What SAC, TD3 and DDPG share (LibTorch; included only by rl/*.cpp and the tests): the MLP actor
// and Q networks, target-network copies and Polyak averaging, the TD target with its done mask,
// the smoothness term on the deterministic action, and the training loop (collect → replay buffer
// → updates → epoch records → checkpoint) that calls an algorithm's update.
#include <torch/torch.h>

#include <map>
#include <string>
#include <utility>

#include "core/rng.hpp"
#include "rl/offpolicy.hpp"
#include "rl/replay_buffer.hpp"

namespace sapps {

// The start of every algorithm's run: one thread for torch and BLAS (use_blas_threads,
// rl/torch_util.hpp), torch's generator seeded for the network initialisation only, and the run's
// random stream `stream` of run.seed, from which every later draw comes.
Rng start_offpolicy(const OffPolicyRun& run, uint64_t stream);

// Linear-activation for each hidden width, then a plain Linear output layer.
struct MlpImpl : torch::nn::Module {
  MlpImpl(int in, const std::vector<int>& hidden, int out, const std::string& activation);
  torch::Tensor forward(torch::Tensor x);
  std::vector<torch::nn::Linear> layers;
  std::string activation;
};
TORCH_MODULE(Mlp);

// Q(s, a) on concat[s, a]; B values.
struct QNetworkImpl : torch::nn::Module {
  QNetworkImpl(int state_dim, int action_dim, const OffPolicyConfig& shape);  // its hidden layers and activation
  torch::Tensor forward(const torch::Tensor& s, const torch::Tensor& a);
  Mlp net{nullptr};
};
TORCH_MODULE(QNetwork);

// The env's Box as a = tanh(·)·scale + bias (buffers, so they travel in the checkpoint).
struct ActionBounds {
  torch::Tensor scale, bias, low, high;  // 1 × A each
  explicit ActionBounds(const Box& box);
};

// TD3/DDPG actor: a = tanh(Mlp(s))·scale + bias.
struct DeterministicActorImpl : torch::nn::Module {
  DeterministicActorImpl(int state_dim, int action_dim, const OffPolicyConfig& shape, const ActionBounds& bounds);
  torch::Tensor forward(const torch::Tensor& s);
  Mlp net{nullptr};
  torch::Tensor scale, bias;
};
TORCH_MODULE(DeterministicActor);

// SAC actor: a trunk with a mean head and a log σ head; a = tanh(u)·scale + bias, u ~ N(μ, σ²).
struct GaussianActorImpl : torch::nn::Module {
  // Hidden layers, activation and the log σ range from `shape`.
  GaussianActorImpl(int state_dim, int action_dim, const OffPolicyConfig& shape, const ActionBounds& bounds);
  std::pair<torch::Tensor, torch::Tensor> mean_log_std(const torch::Tensor& s);
  torch::Tensor deterministic(const torch::Tensor& s);  // tanh(μ(s))·scale + bias
  // A reparameterised sample from standard-normal `noise` (B × A): the action and log π(a|s) (B).
  std::pair<torch::Tensor, torch::Tensor> sample(const torch::Tensor& s, const torch::Tensor& noise);
  Mlp trunk{nullptr};
  torch::nn::Linear mean{nullptr}, log_std{nullptr};
  torch::Tensor scale, bias;
  double log_std_min, log_std_max;
};
TORCH_MODULE(GaussianActor);

// The actor's actions for n states (row-major doubles), without gradient: TD3's and DDPG's
// deterministic policy.
void actor_actions(DeterministicActor& actor, const std::vector<double>& states, int n, std::vector<double>& actions);

// target ← online (parameters and buffers): a target net starts as a copy.
void hard_update(torch::nn::Module& target, const torch::nn::Module& online);
// target ← (1 − τ)·target + τ·online.
void polyak_update(torch::nn::Module& target, const torch::nn::Module& online, double tau);

// y = r + γ·(1 − terminated)·next_value. A truncated transition has terminated = 0: it bootstraps.
torch::Tensor td_target(const torch::Tensor& reward, const torch::Tensor& terminated, const torch::Tensor& next_value,
                        double gamma);

// n states (flat doubles, n × S) as an n × S float tensor; a tensor back to flat doubles.
torch::Tensor states_tensor(const std::vector<double>& states, int n);
void to_doubles(const torch::Tensor& t, std::vector<double>& out);

// The parameters of two networks (twin critics under one optimiser).
std::vector<torch::Tensor> parameters_of(const torch::nn::Module& a, const torch::nn::Module& b);

// rows × cols standard normals from `rng` (float32).
torch::Tensor normal_tensor(Rng& rng, int64_t rows, int64_t cols);

// The SAPPS or CAPS term (rl/regularisers.hpp) on the deterministic action `det` at the minibatch's
// pairs (s, s′) (and s̄ ~ N(s, σ²) for CAPS); a zero scalar for kind "none".
torch::Tensor actor_regulariser(const OffPolicyRun& run, Rng& rng, const torch::Tensor& s, const torch::Tensor& s2,
                                const std::function<torch::Tensor(const torch::Tensor&)>& det);

// Stores a vector step's N transitions: s′ is the true last observation of an ended episode
// (vs.final_obs), not the reset observation; only `terminated` is stored as the done flag.
void add_vector_step(ReplayBuffer& buffer, const std::vector<double>& obs, const std::vector<double>& actions,
                     const VectorStep& vs, int N, int S, int A);

struct Batch {
  torch::Tensor s, a, r, s2, terminated;  // B × S, B × A, B, B × S, B
};

// Per-epoch means of logged values (a key logged on some updates only is averaged over those).
struct LossLog {
  std::map<std::string, std::pair<double, int64_t>> sums;
  void add(const std::string& key, double v) {
    auto& e = sums[key];
    e.first += v;
    ++e.second;
  }
};

// TD3's and DDPG's actor step: loss −Q(s, μ(s)) plus the smoothness term, one Adam step of the actor
// (the gradients it leaves in Q are cleared by the critic's next zero_grad). Logs loss_actor, loss_reg.
void deterministic_actor_step(const OffPolicyRun& run, Rng& rng, const Batch& b, DeterministicActor& actor, QNetwork& q,
                              torch::optim::Adam& opt, LossLog& log);

// An algorithm as the loop sees it. mean_actions (PolicyView) is the deterministic policy.
// What DDPG and TD3 share: the run, its random stream, the action size and bounds, a deterministic
// actor, its target (a copy at the start) and the actor's Adam. An agent derives from it and builds its
// Q networks after it (the networks' random initialisation follows that order).
struct DeterministicActorParts {
  DeterministicActorParts(const OffPolicyRun& run, int S, int A, const Box& action_space, Rng& rng)
      : run_(run),
        rng_(rng),
        A_(A),
        bounds_(action_space),
        actor_(S, A, run.offpolicy, bounds_),
        actor_target_(S, A, run.offpolicy, bounds_),
        actor_opt_(actor_->parameters(), torch::optim::AdamOptions(run.offpolicy.actor_lr)) {
    hard_update(*actor_target_, *actor_);
  }
  const OffPolicyRun& run_;
  Rng& rng_;
  int A_;
  ActionBounds bounds_;
  DeterministicActor actor_, actor_target_;
  torch::optim::Adam actor_opt_;
};

class OffPolicyAgent : public PolicyView {
 public:
  // Exploration actions for n states (within the action bounds).
  virtual void explore(const std::vector<double>& obs, int n, std::vector<double>& actions) = 0;
  virtual void episode_ended(int /*env*/) {}
  virtual void update(const Batch& batch, LossLog& log) = 0;
  virtual void save(torch::serialize::OutputArchive& nets) = 0;  // every network, online and target
};

// The training loop. The first learning_starts transitions use uniform random actions. `rng` is the
// run's stream (random actions and minibatch draws; the agent draws its noise from the same stream).
TrainSummary run_offpolicy(const std::string& algo, const OffPolicyRun& run, VectorEnv& envs, OffPolicyAgent& agent,
                           Rng& rng, const Evaluator& evaluate, const EpochSink& on_epoch, const ProgressFn& progress);

}  // namespace sapps
