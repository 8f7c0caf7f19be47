// PPO end to end on a small task: it learns, it is deterministic, and a resumed run ends exactly as
// an uninterrupted one.
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>

#include "envs/ao/frame_stack.hpp"
#include "rl/ppo.hpp"
#include "tests/rl/target_env.hpp"

namespace sapps {
namespace {

using test::evaluate_target;
using test::target_envs;

PpoRun small_run(uint64_t seed) {
  PpoRun r;
  r.network.kind = "mlp";
  r.network.hidden = 32;
  r.network.max_action = 0;  // unbounded mean, as the MuJoCo networks
  r.network.log_std_init = -0.5;
  r.ppo.lr = 3e-3;
  r.ppo.gamma = 0.9;
  r.ppo.gae_lambda = 0.95;
  r.ppo.clip = 0.2;
  r.ppo.value_clip = false;
  r.ppo.norm_adv = true;
  r.ppo.ent_coef = 0.0;
  r.ppo.vf_coef = 0.5;
  r.ppo.steps_per_collect = 200;
  r.ppo.repeat_per_collect = 10;
  r.ppo.batch_size = 50;
  r.total_steps = 30000;
  r.steps_per_epoch = 3000;
  r.seed = seed;
  return r;
}

TEST(Ppo, LearnsTheTargetTask) {
  // Zero action scores −10.0 on these test targets' scale; a good policy about −3.
  VectorEnv envs = target_envs(10);
  std::vector<double> returns;
  const TrainSummary s = train_ppo(small_run(1), envs, evaluate_target,
                                   [&](const nlohmann::json& j) { returns.push_back(j["test_return"].get<double>()); });
  ASSERT_EQ(returns.size(), 11u);  // epoch 0 and 10 epochs
  EXPECT_LT(returns.front(), -7.0);
  EXPECT_GT(s.last_eval.return_mean, -4.0) << "PPO did not learn the 1-D target task in 30k steps";
  EXPECT_EQ(s.steps, 30000);
}

TEST(Ppo, WithSappsAndCapsTermsItStillLearns) {
  for (const char* kind : {"sapps", "caps"}) {
    PpoRun r = small_run(2);
    r.regulariser.kind = kind;
    r.sapps.lambda = 0.01, r.sapps.c_hm = 1.0, r.sapps.distance = "full";
    r.caps.lambda_t = 0.01, r.caps.lambda_s = 0.01, r.caps.sigma = 0.05, r.caps.noise_on = "state";
    VectorEnv envs = target_envs(10);
    const TrainSummary s = train_ppo(r, envs, evaluate_target, {});
    EXPECT_GT(s.last_eval.return_mean, -4.5) << kind;
  }
}

std::vector<nlohmann::json> records_of(const PpoRun& r, std::function<void(int64_t)> on_progress = {}) {
  VectorEnv envs = target_envs(10);
  std::vector<nlohmann::json> out;
  train_ppo(
      r, envs, evaluate_target,
      [&](const nlohmann::json& j) {
        nlohmann::json k = j;
        k.erase("wall_s");
        k.erase("steps_per_s");
        out.push_back(k);
      },
      [&](int64_t steps, int64_t, double) {
        if (on_progress) on_progress(steps);
      });
  return out;
}

TEST(Ppo, SameSeedSameRecords) {
  PpoRun r = small_run(5);
  r.total_steps = 6000;
  r.regulariser.kind = "sapps";
  r.sapps.distance = "full";
  const auto a = records_of(r), b = records_of(r);
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(a, b);
  PpoRun other = r;
  other.seed = 6;
  EXPECT_NE(records_of(other), a);
}

// Two learner shards (train.learner_threads = 2): each minibatch's halves on two threads, their
// gradients summed in shard order. Repeatable; the same arithmetic as one shard up to rounding (a
// wrong shard weight or a lost half would move the records far more); one shard is unchanged.
TEST(Ppo, TwoLearnerShardsSameRecordsAndTheSameMathAsOne) {
  for (const char* kind : {"sapps", "caps", "none"}) {
    SCOPED_TRACE(kind);
    PpoRun r = small_run(7);
    r.network.hidden = 64;
    r.ppo.batch_size = 101;  // odd: shards of 50 and 51 rows, 101 and 97 + 2 left over
    r.ppo.repeat_per_collect = 2;
    r.total_steps = 3000;
    r.steps_per_epoch = 1000;
    r.regulariser.kind = kind;
    r.sapps.distance = "full";
    const auto one = records_of(r);
    r.learner_threads = 2;
    const auto a = records_of(r), b = records_of(r);
    ASSERT_EQ(a.size(), 4u);
    EXPECT_EQ(a, b);
    EXPECT_NE(a, one);  // the sums are rounded in another order
    for (size_t e = 1; e < a.size(); ++e)
      for (const char* k : {"loss_clip", "loss_vf", "loss_reg", "test_return"}) {
        const double x = a[e][k].get<double>(), y = one[e][k].get<double>();
        EXPECT_NEAR(x, y, 1e-3 * (std::abs(y) + 1e-3)) << k << " epoch " << e;
      }
  }
}

// LipsNet-G and -L (network.kind = ao on a frame-stacked target task, whose state has the AO layout)
// with two learner shards: each shard's forward returns its own K, so the shards run at once and the
// records repeat; they agree with one shard up to rounding.
TEST(Ppo, LipsNetInTwoLearnerShardsSameRecordsAndTheSameMathAsOne) {
  for (const char* kind : {"lipsnet_g", "lipsnet_l"}) {
    SCOPED_TRACE(kind);
    PpoRun r = small_run(9);
    r.network.kind = "ao";
    r.network.hidden = 24;
    r.network.max_action = 1.0;
    r.stack = 3;
    r.frame_obs_dim = 1;
    r.regulariser.kind = kind;
    r.lipsnet.k_hidden = 8;
    r.ppo.batch_size = 101;
    r.ppo.repeat_per_collect = 2;
    r.total_steps = 2000;
    r.steps_per_epoch = 1000;
    auto records = [&](const PpoRun& run) {
      std::vector<std::unique_ptr<Env>> envs;
      for (int i = 0; i < 10; ++i) envs.push_back(std::make_unique<FrameStack>(std::make_unique<test::TargetEnv>(i), 3));
      VectorEnv venv(std::move(envs), 1);
      std::vector<nlohmann::json> out;
      train_ppo(run, venv, {}, [&](const nlohmann::json& j) {
        nlohmann::json k = j;
        k.erase("wall_s");
        k.erase("steps_per_s");
        out.push_back(k);
      });
      return out;
    };
    const auto one = records(r);
    r.learner_threads = 2;
    const auto a = records(r), b = records(r);
    ASSERT_EQ(a.size(), 3u);
    EXPECT_EQ(a, b);
    for (size_t e = 1; e < a.size(); ++e)
      for (const char* k : {"loss_clip", "loss_vf", "lipsnet_k", "update_action_fluctuation"}) {
        ASSERT_TRUE(a[e].contains(k)) << k;
        const double x = a[e][k].get<double>(), y = one[e][k].get<double>();
        EXPECT_NEAR(x, y, 1e-3 * (std::abs(y) + 1e-3)) << k << " epoch " << e;
      }
  }
}

TEST(Ppo, ResumedRunEndsExactlyAsAnUninterruptedOne) {
  const std::string dir = testing::TempDir() + "/sapps_resume_test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir + "/a");
  std::filesystem::create_directories(dir + "/b");
  PpoRun r = small_run(9);
  r.total_steps = 12000;
  r.checkpoint_every_epochs = 1;
  r.regulariser.kind = "caps";
  r.caps.noise_on = "state", r.caps.sigma = 0.1;
  r.out_dir = dir + "/a";
  const auto whole = records_of(r);
  // Interrupted after epoch 2's checkpoint (in the middle of epoch 3), then resumed.
  r.out_dir = dir + "/b";
  struct Killed {};
  EXPECT_THROW(records_of(r, [](int64_t steps) {
                 if (steps >= 7000) throw Killed{};
               }),
               Killed);
  r.resume = true;
  const auto rest = records_of(r);
  ASSERT_EQ(rest.size(), 2u);  // epochs 3 and 4
  EXPECT_EQ(rest.back(), whole.back());
  EXPECT_EQ(rest.front(), whole[whole.size() - 2]);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace sapps
