// TD3 (Fujimoto et al. 2018), after CleanRL's td3_continuous_action.py: twin Q networks, target
// policy smoothing (clipped Gaussian noise on the target action), and delayed actor and target
// updates. Exploration: Gaussian noise on the actor's action. Optional: the SAPPS/CAPS term on the
// actor's action. The loop around update() is run_offpolicy (rl/offpolicy_common.cpp).
#include <c10/core/InferenceMode.h>

#include "core/error.hpp"
#include "rl/offpolicy_common.hpp"

namespace sapps {

namespace {

class Td3 : public OffPolicyAgent, private DeterministicActorParts {
 public:
  Td3(const OffPolicyRun& run, int S, int A, const Box& action_space, Rng& rng)
      : DeterministicActorParts(run, S, A, action_space, rng),
        q1_(S, A, run.offpolicy),
        q2_(S, A, run.offpolicy),
        q1_target_(S, A, run.offpolicy),
        q2_target_(S, A, run.offpolicy),
        q_opt_(parameters_of(*q1_, *q2_), torch::optim::AdamOptions(run.offpolicy.critic_lr)) {
    hard_update(*q1_target_, *q1_);
    hard_update(*q2_target_, *q2_);
  }

  void mean_actions(const std::vector<double>& states, int n, std::vector<double>& actions) override {
    actor_actions(actor_, states, n, actions);
  }

  // a = clip(μ(s) + N(0, (σ·scale)²), low, high).
  void explore(const std::vector<double>& states, int n, std::vector<double>& actions) override {
    c10::InferenceMode guard;
    const torch::Tensor noise = normal_tensor(rng_, n, A_) * (run_.offpolicy.exploration_sigma * bounds_.scale);
    const torch::Tensor a = actor_->forward(states_tensor(states, n)) + noise;
    to_doubles(torch::max(torch::min(a, bounds_.high), bounds_.low), actions);
  }

  void update(const Batch& b, LossLog& log) override {
    const int64_t B = b.s.size(0);
    // ---- critics: y = r + γ(1 − terminated)·min Q̄(s′, clip(μ̄(s′) + clip(ε))) ----
    torch::Tensor y;
    {
      torch::NoGradGuard ng;
      const torch::Tensor eps = torch::clamp(normal_tensor(rng_, B, A_) * run_.offpolicy.target_noise, -run_.offpolicy.target_noise_clip,
                                             run_.offpolicy.target_noise_clip) *
                                bounds_.scale;
      const torch::Tensor a2 = torch::max(torch::min(actor_target_->forward(b.s2) + eps, bounds_.high), bounds_.low);
      const torch::Tensor q_next = torch::min(q1_target_->forward(b.s2, a2), q2_target_->forward(b.s2, a2));
      y = td_target(b.r, b.terminated, q_next, run_.offpolicy.gamma);
    }
    const torch::Tensor q1 = q1_->forward(b.s, b.a), q2 = q2_->forward(b.s, b.a);
    const torch::Tensor loss_q = torch::mse_loss(q1, y) + torch::mse_loss(q2, y);
    q_opt_.zero_grad();
    loss_q.backward();
    q_opt_.step();
    log.add("loss_q", loss_q.item<double>());
    log.add("q_mean", q1.mean().item<double>());

    // ---- every policy_delay updates: actor −Q1(s, μ(s)) plus the smoothness term, then the targets ----
    if (++updates_ % run_.offpolicy.policy_delay != 0) return;
    deterministic_actor_step(run_, rng_, b, actor_, q1_, actor_opt_, log);
    polyak_update(*actor_target_, *actor_, run_.offpolicy.tau);
    polyak_update(*q1_target_, *q1_, run_.offpolicy.tau);
    polyak_update(*q2_target_, *q2_, run_.offpolicy.tau);
  }

  void save(torch::serialize::OutputArchive& nets) override {
    torch::serialize::OutputArchive a, at, q1, q2, q1t, q2t;
    actor_->save(a), actor_target_->save(at), q1_->save(q1), q2_->save(q2), q1_target_->save(q1t),
        q2_target_->save(q2t);
    nets.write("actor", a), nets.write("actor_target", at), nets.write("q1", q1), nets.write("q2", q2);
    nets.write("q1_target", q1t), nets.write("q2_target", q2t);
  }

 private:
  QNetwork q1_, q2_, q1_target_, q2_target_;
  torch::optim::Adam q_opt_;
  int64_t updates_ = 0;
};

}  // namespace

TrainSummary train_td3(const OffPolicyRun& run, VectorEnv& envs, const Evaluator& evaluate, const EpochSink& on_epoch,
                       const ProgressFn& progress) {
  if (run.offpolicy.policy_delay <= 0) throw InputError("td3: policy_delay must be > 0");
  if (run.offpolicy.exploration_noise != "gaussian")
    throw InputError("td3: exploration_noise '" + run.offpolicy.exploration_noise + "' (gaussian; ou is DDPG's)");
  Rng rng = start_offpolicy(run, 0x7D3);
  Td3 agent(run, envs.observation_space().size(), envs.action_space().size(), envs.action_space(), rng);
  return run_offpolicy("td3", run, envs, agent, rng, evaluate, on_epoch, progress);
}

}  // namespace sapps
