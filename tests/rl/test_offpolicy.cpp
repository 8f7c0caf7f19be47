// SAC, TD3 and DDPG (rl/offpolicy.hpp) end to end on the 1-D target task, and the parts that the
// thesis's old code got wrong: target nets that start as copies and move by Polyak τ, the done
// mask (no bootstrap through termination, bootstrap through truncation), seeding, and the α floor.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <memory>

#include "rl/offpolicy.hpp"
#include "rl/offpolicy_common.hpp"
#include "tests/rl/target_env.hpp"

namespace sapps {
namespace {

using test::evaluate_target;
using test::target_envs;

OffPolicyRun small_run(uint64_t seed) {
  OffPolicyRun r;
  r.offpolicy.hidden = 64;
  r.offpolicy.actor_lr = 1e-3;
  r.offpolicy.critic_lr = 1e-3;
  r.offpolicy.gamma = 0.9;
  r.offpolicy.tau = 0.01;
  r.offpolicy.batch_size = 64;
  r.offpolicy.learning_starts = 500;
  r.offpolicy.train_frequency = 1;
  r.offpolicy.gradient_steps = 2;  // 2 envs: one update per transition
  r.offpolicy.sac_alpha_init = 0.1;
  r.total_steps = 4000;
  r.steps_per_epoch = 1000;
  r.seed = seed;
  return r;
}

using TrainFn = TrainSummary (*)(const OffPolicyRun&, VectorEnv&, const Evaluator&, const EpochSink&,
                                 const ProgressFn&);

std::vector<nlohmann::json> records_of(TrainFn train, const OffPolicyRun& r, TrainSummary* summary = nullptr) {
  VectorEnv envs = target_envs(2);
  std::vector<nlohmann::json> out;
  const TrainSummary s = train(
      r, envs, evaluate_target,
      [&](const nlohmann::json& j) {
        nlohmann::json k = j;
        k.erase("wall_s");
        k.erase("steps_per_s");
        out.push_back(k);
      },
      {});
  if (summary) *summary = s;
  return out;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// 4000 transitions (500 random, then one update each): the untrained policy scores below −7,
// the trained one above `threshold` (full speed to the target ≈ −0.5; all three reach about −0.6 to −0.8).
void expect_learns(TrainFn train, const OffPolicyRun& r, double threshold, const char* what) {
  const auto t0 = std::chrono::steady_clock::now();
  TrainSummary s;
  const auto rec = records_of(train, r, &s);
  ASSERT_EQ(rec.size(), size_t(r.total_steps / r.steps_per_epoch + 1)) << what;
  EXPECT_LT(rec.front()["test_return"].get<double>(), -7.0) << what;
  EXPECT_GT(s.last_eval.return_mean, threshold) << what << " did not learn the 1-D target task in "
                                                << r.total_steps << " steps";
  EXPECT_EQ(s.steps, r.total_steps);
  std::printf("%s: test return %.2f in %.1f s\n", what, s.last_eval.return_mean, seconds_since(t0));
}

TEST(Sac, LearnsTheTargetTask) { expect_learns(train_sac, small_run(1), -1.5, "sac"); }

TEST(Td3, LearnsTheTargetTask) { expect_learns(train_td3, small_run(1), -1.5, "td3"); }

TEST(Ddpg, LearnsTheTargetTask) {
  OffPolicyRun r = small_run(1);
  r.offpolicy.exploration_noise = "ou";
  r.offpolicy.exploration_sigma = 0.2;
  expect_learns(train_ddpg, r, -2.0, "ddpg (OU noise)");
}

TEST(OffPolicy, WithSappsAndCapsTermsItStillLearns) {
  OffPolicyRun r = small_run(2);
  r.regulariser.kind = "sapps";
  r.sapps.lambda = 0.01, r.sapps.c_hm = 1.0, r.sapps.distance = "full";
  expect_learns(train_td3, r, -2.0, "td3 + sapps");
  r.regulariser.kind = "caps";
  r.caps.lambda_t = 0.01, r.caps.lambda_s = 0.01, r.caps.sigma = 0.05, r.caps.noise_on = "state";
  expect_learns(train_sac, r, -2.0, "sac + caps");
}

TEST(OffPolicy, UnknownRegulariserIsAnError) {
  OffPolicyRun r = small_run(1);
  r.regulariser.kind = "lipsnet_g";
  VectorEnv envs = target_envs(1);
  EXPECT_THROW(train_td3(r, envs, {}, {}), InputError);
}

// ---- target networks ----

std::map<std::string, torch::Tensor> params_in(const std::string& ckpt, const std::string& net, bool actor) {
  torch::serialize::InputArchive in, nets, a;
  in.load_from(ckpt);
  in.read("nets", nets);
  nets.read(net, a);
  std::map<std::string, torch::Tensor> out;
  auto collect = [&](torch::nn::Module& m) {
    m.load(a);
    for (const auto& p : m.named_parameters()) out[p.key()] = p.value().detach().clone();
  };
  OffPolicyConfig shape;
  shape.hidden = 16;  // two hidden layers, relu
  if (actor) {
    DeterministicActor m(1, 1, shape, ActionBounds(Box::uniform({1}, -1, 1)));
    collect(*m);
  } else {
    QNetwork m(1, 1, shape);
    collect(*m);
  }
  return out;
}

// One env step then exactly one update (policy_delay 1), against the same seed with no update: the
// untouched nets are the initial ones, and targets equal online nets there; after the update,
// target = (1 − τ)·initial + τ·online for every parameter.
TEST(OffPolicy, TargetsStartAsCopiesAndMoveByPolyakTau) {
  const std::string dir = testing::TempDir() + "/sapps_offpolicy_targets";
  std::filesystem::remove_all(dir);
  for (const char* algo : {"td3", "sac"}) {
    const TrainFn train = std::string(algo) == "td3" ? train_td3 : train_sac;
    OffPolicyRun r;
    r.offpolicy.hidden = 16;
    r.offpolicy.batch_size = 4;
    r.offpolicy.tau = 0.3;
    r.offpolicy.policy_delay = 1;
    r.total_steps = 1;
    r.steps_per_epoch = 1;
    r.seed = 3;
    r.offpolicy.learning_starts = 10;  // no update
    r.out_dir = dir + "/" + algo + "_init";
    std::filesystem::create_directories(r.out_dir);
    VectorEnv e1 = target_envs(1);
    train(r, e1, {}, {}, {});
    const std::string init = r.out_dir + "/checkpoint.pt";
    r.offpolicy.learning_starts = 1;  // one update after the first step
    r.out_dir = dir + "/" + algo + "_one";
    std::filesystem::create_directories(r.out_dir);
    VectorEnv e2 = target_envs(1);
    const TrainSummary s = train(r, e2, evaluate_target, {}, {});
    const std::string one = r.out_dir + "/checkpoint.pt";

    std::vector<std::pair<std::string, bool>> nets = {{"q1", false}, {"q2", false}};
    if (std::string(algo) == "td3") nets.push_back({"actor", true});
    for (const auto& [name, actor] : nets) {
      const auto online0 = params_in(init, name, actor), target0 = params_in(init, name + "_target", actor);
      const auto online1 = params_in(one, name, actor), target1 = params_in(one, name + "_target", actor);
      for (const auto& [key, w0] : online0) {
        EXPECT_TRUE(torch::equal(w0, target0.at(key))) << algo << " " << name << "." << key;
        EXPECT_FALSE(torch::equal(w0, online1.at(key))) << algo << " " << name << "." << key << " did not move";
        const torch::Tensor expected = 0.7 * w0 + 0.3 * online1.at(key);
        EXPECT_LT((target1.at(key) - expected).abs().max().item<double>(), 1e-6) << algo << " " << name << "." << key;
      }
    }
    // The checkpoint is enough for evaluation: its deterministic policy scores as the run's last test.
    auto loaded = load_offpolicy_policy(one, 1, 1, r);
    EXPECT_DOUBLE_EQ(evaluate_target(*loaded).return_mean, s.last_eval.return_mean) << algo;
  }
  std::filesystem::remove_all(dir);
}

// ---- done mask ----

TEST(OffPolicy, TerminatedDoesNotBootstrapTruncatedDoes) {
  // Three envs in one vector step: 0 terminated, 1 truncated (both auto-reset to 0.5), 2 continues.
  const int N = 3, S = 1, A = 1;
  VectorStep vs;
  vs.obs = {0.5, 0.5, 2.0};
  vs.rewards = {1, 1, 1};
  vs.terminated = {1, 0, 0};
  vs.truncated = {0, 1, 0};
  vs.final_obs = {{7.0}, {8.0}, {}};
  ReplayBuffer buffer(10, S, A);
  add_vector_step(buffer, {0.1, 0.2, 0.3}, {0.0, 0.0, 0.0}, vs, N, S, A);
  ASSERT_EQ(buffer.size(), 3);
  // s′ is the episode's true last observation, not the reset one.
  EXPECT_EQ(buffer.next_state(0)[0], 7.0f);
  EXPECT_EQ(buffer.next_state(1)[0], 8.0f);
  EXPECT_EQ(buffer.next_state(2)[0], 2.0f);
  EXPECT_EQ(buffer.terminated(0), 1.0f);
  EXPECT_EQ(buffer.terminated(1), 0.0f);  // truncation is not a terminal state
  EXPECT_EQ(buffer.terminated(2), 0.0f);
  const torch::Tensor r = torch::tensor({buffer.reward(0), buffer.reward(1), buffer.reward(2)});
  const torch::Tensor term = torch::tensor({buffer.terminated(0), buffer.terminated(1), buffer.terminated(2)});
  const torch::Tensor y = td_target(r, term, torch::tensor({5.0f, 5.0f, 5.0f}), 0.9);
  EXPECT_FLOAT_EQ(y[0].item<float>(), 1.0f);  // r only
  EXPECT_FLOAT_EQ(y[1].item<float>(), 5.5f);  // r + γ·Q(s′)
  EXPECT_FLOAT_EQ(y[2].item<float>(), 5.5f);
}

// One-step episodes with reward 1 from a constant observation: if they terminate, Q = 1; if they
// are truncated, the trainer must bootstrap, Q = 1/(1 − γ) = 10 (γ = 0.9). Checks the mask inside
// each trainer, not only td_target.
class OneStepEnv : public Env {
 public:
  explicit OneStepEnv(bool terminate) : terminate_(terminate) {
    obs_ = Box::uniform({1}, -1, 1);
    act_ = Box::uniform({1}, -1, 1);
  }
  const Box& observation_space() const override { return obs_; }
  const Box& action_space() const override { return act_; }
  void reset(std::optional<uint64_t>, std::vector<double>& obs, Info& info) override {
    obs = {0.0};
    info.clear();
  }
  void step(const std::vector<double>& action, Transition& out) override {
    check_action(action, 1);
    out.obs = {0.0};
    out.reward = 1.0;
    out.terminated = terminate_;
    out.truncated = !terminate_;
    out.info.clear();
  }

 private:
  bool terminate_;
  Box obs_, act_;
};

TEST(OffPolicy, TrainersBootstrapThroughTruncationOnly) {
  OffPolicyRun r = small_run(8);
  r.offpolicy.hidden = 32;
  r.offpolicy.tau = 0.05;
  r.offpolicy.learning_starts = 100;
  r.total_steps = 1500;
  r.steps_per_epoch = 250;  // the last record's q_mean is the mean over the last 250 updates
  for (TrainFn train : {train_sac, train_td3, train_ddpg}) {
    double q[2];
    for (int terminate = 0; terminate < 2; ++terminate) {
      std::vector<std::unique_ptr<Env>> e;
      for (int i = 0; i < 2; ++i) e.push_back(std::make_unique<OneStepEnv>(terminate == 1));
      VectorEnv envs(std::move(e), 1);
      double last_q = 0;
      train(r, envs, {}, [&](const nlohmann::json& j) { if (j.contains("q_mean")) last_q = j["q_mean"]; }, {});
      q[terminate] = last_q;
    }
    EXPECT_NEAR(q[1], 1.0, 0.1) << "terminated episodes must not bootstrap";
    EXPECT_NEAR(q[0], 10.0, 2.0) << "truncated episodes must bootstrap";
  }
}

// ---- seeding and the α floor ----

TEST(OffPolicy, SameSeedSameRecords) {
  OffPolicyRun r = small_run(5);
  r.total_steps = 1000;
  r.steps_per_epoch = 500;
  r.offpolicy.learning_starts = 200;
  r.regulariser.kind = "sapps";
  r.sapps.distance = "full";
  for (TrainFn train : {train_sac, train_td3, train_ddpg}) {
    const auto a = records_of(train, r), b = records_of(train, r);
    ASSERT_EQ(a.size(), 3u);
    EXPECT_EQ(a, b);
    OffPolicyRun other = r;
    other.seed = 6;
    EXPECT_NE(records_of(train, other), a);
  }
}

// A target entropy far below reach drives log α down; α used never falls below the floor (the
// thesis's semi-learned α), while exp(log α) does, and without the floor α itself falls below it.
TEST(Sac, AlphaFloorHonoured) {
  OffPolicyRun r = small_run(4);
  r.total_steps = 800;
  r.steps_per_epoch = 200;
  r.offpolicy.learning_starts = 200;
  r.offpolicy.sac_alpha_init = 1.0;
  r.offpolicy.sac_alpha_lr = 0.05;
  r.offpolicy.sac_target_entropy = -50;
  r.offpolicy.sac_alpha_floor = 0.4;
  const auto rec = records_of(train_sac, r);
  ASSERT_EQ(rec.size(), 5u);
  for (size_t e = 1; e < rec.size(); ++e) EXPECT_GE(rec[e]["alpha"].get<double>(), 0.4) << "epoch " << e;
  EXPECT_NEAR(rec.back()["alpha"].get<double>(), 0.4, 1e-12);  // a mean of 200 values 0.4
  EXPECT_LT(rec.back()["alpha_learned"].get<double>(), 0.4);
  r.offpolicy.sac_alpha_floor = 0;
  EXPECT_LT(records_of(train_sac, r).back()["alpha"].get<double>(), 0.4);
}

}  // namespace
}  // namespace sapps
