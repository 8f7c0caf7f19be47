// Soft Actor-Critic (Haarnoja et al. 2018, with the learned temperature), after CleanRL's
// sac_continuous_action.py: twin Q networks with Polyak-averaged targets, a tanh-squashed Gaussian
// actor, one actor and temperature step per critic step. Optional: the thesis's α floor
// (sac_alpha_floor, "semi-learned" α) and the SAPPS/CAPS term on the deterministic action
// tanh(μ(s))·scale + bias. The loop around update() is run_offpolicy (rl/offpolicy_common.cpp).
#include <c10/core/InferenceMode.h>

#include <algorithm>
#include <cmath>

#include "rl/offpolicy_common.hpp"

namespace sapps {

namespace {

class Sac : public OffPolicyAgent {
 public:
  Sac(const OffPolicyRun& run, int S, int A, const Box& action_space, Rng& rng)
      : run_(run),
        rng_(rng),
        A_(A),
        actor_(S, A, run.offpolicy, ActionBounds(action_space)),
        q1_(S, A, run.offpolicy),
        q2_(S, A, run.offpolicy),
        q1_target_(S, A, run.offpolicy),
        q2_target_(S, A, run.offpolicy),
        actor_opt_(actor_->parameters(), torch::optim::AdamOptions(run.offpolicy.actor_lr)),
        q_opt_(parameters_of(*q1_, *q2_), torch::optim::AdamOptions(run.offpolicy.critic_lr)),
        log_alpha_(torch::full({1}, std::log(run.offpolicy.sac_alpha_init), torch::requires_grad())),
        alpha_opt_({log_alpha_}, torch::optim::AdamOptions(run.offpolicy.sac_alpha_lr)) {
    hard_update(*q1_target_, *q1_);
    hard_update(*q2_target_, *q2_);
    target_entropy_ = run.offpolicy.target_entropy(A);
    alpha_ = current_alpha();
  }

  // α as used: exp(log α), never below the floor (log α itself is not clamped, as the thesis).
  double current_alpha() const { return std::max(std::exp(log_alpha_.item<double>()), run_.offpolicy.sac_alpha_floor); }

  void mean_actions(const std::vector<double>& states, int n, std::vector<double>& actions) override {
    c10::InferenceMode guard;
    to_doubles(actor_->deterministic(states_tensor(states, n)), actions);
  }

  void explore(const std::vector<double>& states, int n, std::vector<double>& actions) override {
    c10::InferenceMode guard;
    const torch::Tensor noise = normal_tensor(rng_, n, A_);
    to_doubles(actor_->sample(states_tensor(states, n), noise).first, actions);
  }

  void update(const Batch& b, LossLog& log) override {
    const int64_t B = b.s.size(0);
    // ---- critics: y = r + γ(1 − terminated)(min Q̄(s′, a′) − α log π(a′|s′)), a′ ~ π(·|s′) ----
    torch::Tensor y;
    {
      torch::NoGradGuard ng;
      const auto [a2, logp2] = actor_->sample(b.s2, normal_tensor(rng_, B, A_));
      const torch::Tensor q_next = torch::min(q1_target_->forward(b.s2, a2), q2_target_->forward(b.s2, a2));
      y = td_target(b.r, b.terminated, q_next - alpha_ * logp2, run_.offpolicy.gamma);
    }
    const torch::Tensor q1 = q1_->forward(b.s, b.a), q2 = q2_->forward(b.s, b.a);
    const torch::Tensor loss_q = torch::mse_loss(q1, y) + torch::mse_loss(q2, y);
    q_opt_.zero_grad();
    loss_q.backward();
    q_opt_.step();

    // ---- actor: α log π(a|s) − min Q(s, a), a ~ π(·|s) reparameterised, plus the smoothness term ----
    const auto [a_pi, logp] = actor_->sample(b.s, normal_tensor(rng_, B, A_));
    const torch::Tensor q_pi = torch::min(q1_->forward(b.s, a_pi), q2_->forward(b.s, a_pi));
    const torch::Tensor reg =
        actor_regulariser(run_, rng_, b.s, b.s2, [&](const torch::Tensor& s) { return actor_->deterministic(s); });
    const torch::Tensor loss_actor = (alpha_ * logp - q_pi).mean() + reg;
    actor_opt_.zero_grad();
    loss_actor.backward();  // also leaves gradients in the Q nets; q_opt_.zero_grad() clears them
    actor_opt_.step();

    // ---- temperature: −α·(log π + target entropy), on log α ----
    if (run_.offpolicy.sac_autotune) {
      const torch::Tensor loss_alpha = -(log_alpha_.exp() * (logp.detach() + target_entropy_)).mean();
      alpha_opt_.zero_grad();
      loss_alpha.backward();
      alpha_opt_.step();
      alpha_ = current_alpha();
      log.add("loss_alpha", loss_alpha.item<double>());
    }

    polyak_update(*q1_target_, *q1_, run_.offpolicy.tau);
    polyak_update(*q2_target_, *q2_, run_.offpolicy.tau);

    log.add("loss_q", loss_q.item<double>());
    log.add("loss_actor", loss_actor.item<double>());
    log.add("loss_reg", reg.item<double>());
    log.add("q_mean", q1.mean().item<double>());
    log.add("entropy", -logp.mean().item<double>());
    log.add("alpha", alpha_);
    log.add("alpha_learned", std::exp(log_alpha_.item<double>()));
  }

  void save(torch::serialize::OutputArchive& nets) override {
    torch::serialize::OutputArchive a, q1, q2, q1t, q2t;
    actor_->save(a), q1_->save(q1), q2_->save(q2), q1_target_->save(q1t), q2_target_->save(q2t);
    nets.write("actor", a), nets.write("q1", q1), nets.write("q2", q2);
    nets.write("q1_target", q1t), nets.write("q2_target", q2t);
    nets.write("log_alpha", log_alpha_.detach());
  }

 private:
  const OffPolicyRun& run_;
  Rng& rng_;
  int A_;
  GaussianActor actor_;
  QNetwork q1_, q2_, q1_target_, q2_target_;
  torch::optim::Adam actor_opt_, q_opt_;
  torch::Tensor log_alpha_;
  torch::optim::Adam alpha_opt_;
  double target_entropy_ = 0, alpha_ = 1;
};

}  // namespace

TrainSummary train_sac(const OffPolicyRun& run, VectorEnv& envs, const Evaluator& evaluate, const EpochSink& on_epoch,
                       const ProgressFn& progress) {
  Rng rng = start_offpolicy(run, 0x5AC);
  Sac agent(run, envs.observation_space().size(), envs.action_space().size(), envs.action_space(), rng);
  return run_offpolicy("sac", run, envs, agent, rng, evaluate, on_epoch, progress);
}

}  // namespace sapps
