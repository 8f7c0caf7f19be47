// DDPG (Lillicrap et al. 2016), after CleanRL's ddpg_continuous_action.py: one Q network and a
// deterministic actor, both with Polyak-averaged targets updated after every step. Exploration:
// Gaussian or Ornstein-Uhlenbeck noise on the actor's action. Optional: the SAPPS/CAPS term on the
// actor's action. The loop around update() is run_offpolicy (rl/offpolicy_common.cpp).
#include <c10/core/InferenceMode.h>

#include "core/error.hpp"
#include "rl/offpolicy_common.hpp"

namespace sapps {

namespace {

class Ddpg : public OffPolicyAgent, private DeterministicActorParts {
 public:
  Ddpg(const OffPolicyRun& run, int N, int S, int A, const Box& action_space, Rng& rng)
      : DeterministicActorParts(run, S, A, action_space, rng),
        q_(S, A, run.offpolicy),
        q_target_(S, A, run.offpolicy),
        q_opt_(q_->parameters(), torch::optim::AdamOptions(run.offpolicy.critic_lr)),
        ou_(size_t(N) * A, 0.0) {
    hard_update(*q_target_, *q_);
  }

  void mean_actions(const std::vector<double>& states, int n, std::vector<double>& actions) override {
    actor_actions(actor_, states, n, actions);
  }

  // a = clip(μ(s) + noise·scale, low, high); noise Gaussian σ, or OU x ← x − θx + σ·N(0, 1) per env.
  void explore(const std::vector<double>& states, int n, std::vector<double>& actions) override {
    actor_actions(actor_, states, n, actions);
    const bool ou = run_.offpolicy.exploration_noise == "ou";
    const float* scale = bounds_.scale.data_ptr<float>();
    const float* low = bounds_.low.data_ptr<float>();
    const float* high = bounds_.high.data_ptr<float>();
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < A_; ++j) {
        double noise = run_.offpolicy.exploration_sigma * rng_.normal();
        if (ou) {
          double& x = ou_[size_t(i) * A_ + j];
          x += -run_.offpolicy.ou_theta * x + noise;
          noise = x;
        }
        double& a = actions[size_t(i) * A_ + j];
        a = std::clamp(a + noise * scale[j], double(low[j]), double(high[j]));
      }
  }

  void episode_ended(int env) override {
    if (run_.offpolicy.ou_reset_on_episode_end) std::fill_n(ou_.begin() + size_t(env) * A_, A_, 0.0);
  }

  void update(const Batch& b, LossLog& log) override {
    // ---- critic: y = r + γ(1 − terminated)·Q̄(s′, μ̄(s′)) ----
    torch::Tensor y;
    {
      torch::NoGradGuard ng;
      y = td_target(b.r, b.terminated, q_target_->forward(b.s2, actor_target_->forward(b.s2)), run_.offpolicy.gamma);
    }
    const torch::Tensor q = q_->forward(b.s, b.a);
    const torch::Tensor loss_q = torch::mse_loss(q, y);
    q_opt_.zero_grad();
    loss_q.backward();
    q_opt_.step();

    log.add("loss_q", loss_q.item<double>());
    log.add("q_mean", q.mean().item<double>());

    // ---- actor: −Q(s, μ(s)) plus the smoothness term, then the targets ----
    deterministic_actor_step(run_, rng_, b, actor_, q_, actor_opt_, log);
    polyak_update(*actor_target_, *actor_, run_.offpolicy.tau);
    polyak_update(*q_target_, *q_, run_.offpolicy.tau);
  }

  void save(torch::serialize::OutputArchive& nets) override {
    torch::serialize::OutputArchive a, at, q, qt;
    actor_->save(a), actor_target_->save(at), q_->save(q), q_target_->save(qt);
    nets.write("actor", a), nets.write("actor_target", at), nets.write("q1", q), nets.write("q1_target", qt);
  }

 private:
  QNetwork q_, q_target_;
  torch::optim::Adam q_opt_;
  std::vector<double> ou_;  // OU state per env and action dimension
};

}  // namespace

TrainSummary train_ddpg(const OffPolicyRun& run, VectorEnv& envs, const Evaluator& evaluate, const EpochSink& on_epoch,
                        const ProgressFn& progress) {
  if (run.offpolicy.exploration_noise != "gaussian" && run.offpolicy.exploration_noise != "ou")
    throw InputError("ddpg: exploration_noise '" + run.offpolicy.exploration_noise + "' (gaussian | ou)");
  Rng rng = start_offpolicy(run, 0xDD9);
  Ddpg agent(run, envs.size(), envs.observation_space().size(), envs.action_space().size(), envs.action_space(), rng);
  return run_offpolicy("ddpg", run, envs, agent, rng, evaluate, on_epoch, progress);
}

}  // namespace sapps
