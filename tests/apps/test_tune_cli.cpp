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

// The AO env's built-in spaces are the thesis's Table 6.3, key by key, and every bound is a value
// `sapps train` takes (tools/tune.py's builtin_space, read through Debian's python3).
TEST(TuneCli, BuiltInAoSpacesAreTable63) {
  const std::string py = "/usr/bin/python3 -c \"import json,sys; sys.path.insert(0, '" + std::string(SAPPS_CONFIG_DIR) +
                         "/../tools'); import tune; print(json.dumps({k: tune.builtin_space('ao', k) for k in "
                         "('none', 'sapps', 'caps')}))\" 2>&1";
  FILE* p = popen(py.c_str(), "r");
  std::string text;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) text += buf;
  ASSERT_EQ(pclose(p), 0) << text;
  const nlohmann::json j = nlohmann::json::parse(text);
  using V = std::vector<nlohmann::json>;
  const nlohmann::json& c = j["caps"];
  EXPECT_EQ(c["ppo.lr"], (V{"log", 1e-7, 1e-1}));
  EXPECT_EQ(c["ppo.clip"], (V{"float", 0.01, 0.40}));
  EXPECT_EQ(c["ppo.batch_size"], (V{"int", 64, 512}));
  EXPECT_EQ(c["network.hidden"], (V{"int", 80, 640}));
  EXPECT_EQ(c["env.stack"], (V{"int", 1, 10}));
  EXPECT_EQ(c["episode.flat_mirror_at_reset"], (V{"choice", V{true, false}}));
  EXPECT_EQ(c["caps.lambda_t"], (V{"log", 1e-3, 1.0}));
  EXPECT_EQ(c["caps.lambda_s"], (V{"log", 1e-3, 1.0}));
  EXPECT_EQ(j["sapps"]["sapps.lambda"], (V{"log", 1e-3, 1.0}));
  EXPECT_EQ(j["sapps"]["sapps.c_hm"], (V{"log", 1e-2, 1e2}));
  EXPECT_EQ(j["none"].size(), 6u);
  EXPECT_EQ(j["sapps"].size(), 8u);
  EXPECT_EQ(c.size(), 8u);
  // Every low bound in one run, every high bound in another (a choice: its first and last value).
  for (const char* kind : {"sapps", "caps"})
    for (const bool high : {false, true}) {
      std::string sets;
      for (const auto& [key, spec] : j[kind].items()) {
        const nlohmann::json& v = spec[0] == "choice" ? (high ? spec[1].back() : spec[1].front()) : spec[high ? 2 : 1];
        sets += " --set " + key + "=" + v.dump();
      }
      const auto r = run_cli(std::string("config --config ao/quasi_static_dr0_5/") + kind + sets);
      EXPECT_EQ(r.code, 0) << sets << ": " << r.out;
    }
}

}  // namespace
