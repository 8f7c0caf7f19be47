// `sapps tune` (tools/tune.py, Debian's Optuna): trials are sapps train runs, the study is kept in
// SQLite and continued by a rerun, the pruner stops runs on their per-epoch test metric, and a bad
// override exits 2 before any trial.
#include <gtest/gtest.h>

#include <filesystem>

#include "tests/support/cli_run.hpp"

namespace {

using sapps::test::run_cli;
namespace fs = std::filesystem;

const std::string kQuick = " --config quadcopter/sapps --set train.total_steps=20000";

TEST(TuneCli, TrialsAreRunsAndTheStudyContinues) {
  const std::string out = testing::TempDir() + "/sapps_tune";
  fs::remove_all(out);
  const auto r = run_cli("tune" + kQuick + " --trials 3 --pruner none --out " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(r.last["trials"], 3);
  EXPECT_EQ(r.last["complete"], 3);
  EXPECT_TRUE(r.last["best_params"].contains("sapps.lambda")) << r.out;
  EXPECT_TRUE(r.last["best_params"].contains("ppo.lr"));
  EXPECT_TRUE(fs::is_regular_file(out + "/study.db"));
  for (int k = 0; k < 3; ++k) EXPECT_TRUE(fs::is_regular_file(out + "/trial_" + std::to_string(k) + "/result.json")) << k;
  const auto again = run_cli("tune" + kQuick + " --trials 2 --pruner none --out " + out);
  ASSERT_EQ(again.code, 0) << again.out;
  EXPECT_EQ(again.last["trials"], 5);
}

TEST(TuneCli, PrunedTrialsStopEarly) {
  const std::string out = testing::TempDir() + "/sapps_tune_pruned";
  fs::remove_all(out);
  // Every first test return (about -90) is below -10: each trial is pruned at its first report.
  const auto r = run_cli("tune" + kQuick + " --trials 2 --pruner threshold:-10 --out " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(r.last["pruned"], 2);
  EXPECT_FALSE(r.last.contains("best_value"));
  EXPECT_FALSE(fs::exists(out + "/trial_0/result.json"));  // stopped before the end
}

TEST(TuneCli, BadOverrideExitsTwoBeforeAnyTrial) {
  const std::string out = testing::TempDir() + "/sapps_tune_bad";
  fs::remove_all(out);
  const auto r = run_cli("tune --config quadcopter/sapps --set ppo.lrr=1 --out " + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.last["key"], "ppo.lrr");
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
