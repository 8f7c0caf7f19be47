// sapps report through the binary: exit 0 and the JSON of the last line, the files of --out, exit 2 for
// a missing folder or a malformed result.json, and the flat mirror beside the runs on a tiny config.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "tests/exp/fake_runs.hpp"
#include "tests/support/cli_run.hpp"

namespace {

using sapps::test::fresh_dir;
using sapps::test::run_cli;

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(ReportCli, TableJsonAndFiles) {
  const std::string root = fresh_dir("t");
  sapps::test::write_standard_tree(root);
  const auto r = run_cli("report " + root + "/runs --references none --out " + root + "/table/t67");
  ASSERT_EQ(r.code, 0) << r.out;
  ASSERT_TRUE(r.last.is_object()) << r.out;
  ASSERT_EQ(r.last["groups"].size(), 3u) << r.out;
  EXPECT_EQ(r.last["groups"][1]["method"], "PPO+SAPPS");
  EXPECT_EQ(r.last["groups"][1]["n"], 3);
  EXPECT_EQ(r.last["groups"][1]["coupling_mean"], 0.625);
  EXPECT_EQ(r.last["groups"][1]["coupling_std"], 0.125);
  EXPECT_TRUE(r.last["groups"][2]["coupling_std"].is_null());
  EXPECT_TRUE(r.last["references"].empty());
  ASSERT_EQ(r.last["skipped"].size(), 1u);
  EXPECT_NE(r.out.find("| PPO+SAPPS | 3 | 62.50 ± 12.50 |"), std::string::npos) << r.out;
  const std::string md = read_text(root + "/table/t67.md");
  EXPECT_NE(md.find("| PPO+SAPPS | 3 | 62.50 ± 12.50 |"), std::string::npos) << md;
  const std::string csv = read_text(root + "/table/t67.csv");
  EXPECT_EQ(csv.rfind("experiment,mode,velocity,r0,method,", 0), 0u) << csv;
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 4);
}

TEST(ReportCli, BadInputExitsWith2) {
  const std::string root = fresh_dir("t");
  const auto missing = run_cli("report " + root + "/missing --references none");
  EXPECT_EQ(missing.code, 2) << missing.out;
  EXPECT_NE(missing.last.value("error", "").find(root + "/missing"), std::string::npos) << missing.out;

  sapps::test::write_config(root + "/run", "ao/v50/ppo");
  sapps::test::write_text(root + "/run/result.json", "not json");
  const auto malformed = run_cli("report " + root + " --references none");
  EXPECT_EQ(malformed.code, 2) << malformed.out;
  EXPECT_NE(malformed.last.value("error", "").find(root + "/run/result.json"), std::string::npos) << malformed.out;

  const auto bad = run_cli("report " + root + " --references mirror");
  EXPECT_EQ(bad.code, 2) << bad.out;
}

TEST(ReportCli, FlatMirrorBesideTheRuns) {
  const std::string root = fresh_dir("t");
  sapps::test::write_config(root + "/s3", "ao/v50/ppo", {"eval.episodes=2"});
  sapps::test::write_result(root + "/s3", {0.5, 1, 10, 0.25, 3200, 1, 3});
  const auto r = run_cli("report " + root + " --references flat");
  ASSERT_EQ(r.code, 0) << r.out;
  ASSERT_EQ(r.last["references"].size(), 1u) << r.out;
  const auto& flat = r.last["references"][0];
  EXPECT_EQ(flat["method"], "flat mirror");
  EXPECT_EQ(flat["episodes"], 2);
  EXPECT_EQ(flat["seeds"], nlohmann::json({3}));
  ASSERT_TRUE(flat["coupling_mean"].is_number()) << r.out;
  EXPECT_GT(flat["coupling_mean"].get<double>(), 0.0);
  EXPECT_LT(flat["coupling_mean"].get<double>(), 1.0);
  EXPECT_TRUE(flat["action_fluctuation_mean"].is_null());  // a controller has no RL actions
}

}  // namespace

namespace {

// Runs of another length or learning rate never share a mean: they are split into rows, with a
// warning; a seed used twice in one row is flagged (issue 11: 100 k–500 k steps and another lr were
// pooled as "seeds 4" with seeds [0, 0, 0, 0]).
TEST(ReportCli, MixedConfigurationsAreSplitAndDuplicateSeedsFlagged) {
  const std::string root = fresh_dir("t");
  const sapps::test::FakeResult r{0.5, 1, 10, 0.25, 100000, 60, 0};
  for (const auto& [name, sets] : std::vector<std::pair<std::string, std::vector<std::string>>>{
           {"a", {"train.total_steps=100000"}},
           {"b", {"train.total_steps=500000"}},
           {"c", {"train.total_steps=500000", "ppo.lr=1e-4"}},
           {"d", {"train.total_steps=500000", "train.threads=2"}}}) {  // threads change nothing
    sapps::test::write_config(root + "/runs/" + name, "ao/v50/sapps", sets);
    sapps::test::write_result(root + "/runs/" + name, r);
  }
  const auto out = run_cli("report " + root + "/runs --references none");
  ASSERT_EQ(out.code, 0) << out.out;
  const auto& groups = out.last["groups"];
  ASSERT_EQ(groups.size(), 3u) << out.out;
  std::vector<int> sizes;
  for (const auto& g : groups) sizes.push_back(g["n"].get<int>());
  std::sort(sizes.begin(), sizes.end());
  EXPECT_EQ(sizes, (std::vector<int>{1, 1, 2}));
  bool labelled = false;
  for (const auto& g : groups) labelled |= g["method"].get<std::string>().find("train.total_steps=") != std::string::npos;
  EXPECT_TRUE(labelled) << out.out;
  const std::string warnings = out.last["warnings"].dump();
  EXPECT_NE(warnings.find("differ in ppo.lr, train.total_steps"), std::string::npos) << warnings;
  EXPECT_NE(warnings.find("seed 0 appears 2 times"), std::string::npos) << warnings;
  for (const auto& g : groups)
    if (g["n"] == 2) EXPECT_EQ(g["duplicate_seeds"], nlohmann::json::array({0})) << g;
  EXPECT_NE(out.out.find("warning: "), std::string::npos) << "warnings also on stderr";
}

}  // namespace
