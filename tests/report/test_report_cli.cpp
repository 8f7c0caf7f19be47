// sapps report through the binary: exit 0 and the JSON of the last line, the files of --out, exit 2 for
// a missing folder or a malformed result.json, and the flat mirror beside the runs on a tiny config.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "tests/report/fake_runs.hpp"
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
