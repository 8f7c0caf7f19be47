// build_report on fake run folders: grouping by experiment and method, mean ± sample std by hand,
// unfinished runs skipped and listed, the Markdown rows, the CSV numbers, the references' seeds.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <sstream>

#include "core/error.hpp"
#include "exp/report.hpp"
#include "tests/exp/fake_runs.hpp"

namespace {

using namespace sapps;
using sapps::test::fresh_dir;
using sapps::test::write_standard_tree;

const ReportRow& find_row(const std::vector<ReportRow>& rows, const std::string& experiment, const std::string& method) {
  for (const auto& r : rows)
    if (r.experiment == experiment && r.method == method) return r;
  ADD_FAILURE() << "no row " << experiment << " / " << method;
  static ReportRow none;
  return none;
}

const std::string kV50 = "dynamic v=50 m/s r0=0.1 m";
const std::string kV500 = "dynamic v=500 m/s r0=0.1 m";

TEST(Report, GroupsByExperimentAndMethodInTableOrder) {
  const std::string root = fresh_dir("t");
  write_standard_tree(root);
  const ReportTable t = build_report({root}, {}, SAPPS_CONFIG_DIR);
  ASSERT_EQ(t.groups.size(), 3u);
  EXPECT_EQ(t.groups[0].experiment, kV50);
  EXPECT_EQ(t.groups[0].method, "PPO");
  EXPECT_EQ(t.groups[0].kind, "none");
  EXPECT_EQ(t.groups[1].experiment, kV50);
  EXPECT_EQ(t.groups[1].method, "PPO+SAPPS");
  EXPECT_EQ(t.groups[2].experiment, kV500);
  EXPECT_EQ(t.groups[2].method, "PPO+CAPS");
  EXPECT_EQ(t.groups[2].mode, "dynamic");
  EXPECT_EQ(t.groups[2].velocity, 500.0);
  EXPECT_EQ(t.groups[2].r0, 0.1);
  EXPECT_TRUE(t.references.empty());
  ASSERT_EQ(t.skipped.size(), 1u);
  EXPECT_NE(t.skipped[0].find("v50/sapps/seed4"), std::string::npos) << t.skipped[0];
}

TEST(Report, MeansAndSampleStdsByHand) {
  const std::string root = fresh_dir("t");
  write_standard_tree(root);
  const ReportTable t = build_report({root}, {}, SAPPS_CONFIG_DIR);
  const ReportRow& s = find_row(t.groups, kV50, "PPO+SAPPS");
  EXPECT_EQ(s.n, 3);
  EXPECT_EQ(s.seeds, (std::vector<uint64_t>{1, 2, 3}));
  EXPECT_EQ(s.coupling.mean, 0.625);  // (0.5 + 0.625 + 0.75) / 3
  EXPECT_EQ(s.coupling.std, 0.125);   // sqrt(2 · 0.125² / 2)
  EXPECT_EQ(s.action_fluctuation.mean, 2.0);
  EXPECT_EQ(s.action_fluctuation.std, 1.0);
  EXPECT_EQ(s.return_mean.mean, 12.0);
  EXPECT_EQ(s.return_mean.std, 2.0);
  EXPECT_EQ(s.sm.mean, 0.25);
  EXPECT_EQ(s.sm.std, 0.0);
  EXPECT_EQ(s.steps, 1600);  // the fewest
  EXPECT_EQ(s.wall_s, 2.0);

  const ReportRow& p = find_row(t.groups, kV50, "PPO");
  EXPECT_EQ(p.n, 2);
  EXPECT_EQ(p.coupling.mean, 0.5);
  EXPECT_DOUBLE_EQ(p.coupling.std, std::sqrt(0.125));  // sqrt((0.25² + 0.25²) / 1)
  EXPECT_EQ(p.action_fluctuation.mean, 5.0);
  EXPECT_DOUBLE_EQ(p.action_fluctuation.std, std::sqrt(2.0));
  EXPECT_EQ(p.sm.mean, 0.75);
  EXPECT_EQ(p.wall_s, 15.0);

  const ReportRow& c = find_row(t.groups, kV500, "PPO+CAPS");
  EXPECT_EQ(c.n, 1);
  EXPECT_EQ(c.coupling.mean, 0.4);
  EXPECT_TRUE(std::isnan(c.coupling.std));  // one seed: no std
}

TEST(Report, JsonLayout) {
  const std::string root = fresh_dir("t");
  write_standard_tree(root);
  const nlohmann::json j = report_json(build_report({root}, {}, SAPPS_CONFIG_DIR));
  ASSERT_EQ(j["groups"].size(), 3u);
  const auto& s = j["groups"][1];
  EXPECT_EQ(s["experiment"], kV50);
  EXPECT_EQ(s["method"], "PPO+SAPPS");
  EXPECT_EQ(s["kind"], "sapps");
  EXPECT_EQ(s["n"], 3);
  EXPECT_EQ(s["coupling_mean"], 0.625);
  EXPECT_EQ(s["coupling_std"], 0.125);
  EXPECT_EQ(s["action_fluctuation_mean"], 2.0);
  EXPECT_EQ(s["action_fluctuation_std"], 1.0);
  EXPECT_EQ(s["return_mean"], 12.0);
  EXPECT_EQ(s["return_std"], 2.0);
  EXPECT_EQ(s["sm_mean"], 0.25);
  EXPECT_EQ(s["sm_std"], 0.0);
  EXPECT_EQ(s["steps"], 1600);
  EXPECT_EQ(s["wall_s_mean"], 2.0);
  EXPECT_TRUE(j["groups"][2]["coupling_std"].is_null());
  EXPECT_TRUE(j["references"].empty());
  ASSERT_EQ(j["skipped"].size(), 1u);
}

TEST(Report, MarkdownRows) {
  const std::string root = fresh_dir("t");
  write_standard_tree(root);
  const std::string md = report_markdown(build_report({root}, {}, SAPPS_CONFIG_DIR));
  EXPECT_NE(md.find("| experiment | method | seeds | coupling % | % of SH | action fluctuation | fluctuation (sampled) | "
                    "return | Sm | steps |"),
            std::string::npos) << md;
  // No Shack–Hartmann row here: "% of SH" is n/a; the sampled fluctuation where result.json has it.
  EXPECT_NE(md.find("| " + kV50 + " | PPO+SAPPS | 3 | 62.50 ± 12.50 | n/a | 2.0000 ± 1.0000 | 2.750 ± 0.250 | 12.000 ± 2.000 | "
                    "0.2500 ± 0.0000 | 1600 |"),
            std::string::npos) << md;
  EXPECT_NE(md.find("| " + kV500 + " | PPO+CAPS | 1 | 40.00 ± – | n/a | 0.5000 ± – | n/a | 5.000 ± – | 0.1250 ± – | 3200 |"),
            std::string::npos) << md;
  EXPECT_LT(md.find("| PPO |"), md.find("| PPO+SAPPS |"));
}

TEST(Report, CsvRoundTripsNumbers) {
  const std::string root = fresh_dir("t");
  write_standard_tree(root);
  const std::string csv = report_csv(build_report({root}, {}, SAPPS_CONFIG_DIR));
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  {
    std::stringstream ss(line);
    for (std::string f; std::getline(ss, f, ',');) header.push_back(f);
  }
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::map<std::string, std::string> row;
    size_t i = 0;
    for (std::string f; i < header.size(); ++i) {
      std::getline(ss, f, ',');
      row[header[i]] = f;
    }
    rows.push_back(row);
  }
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0]["method"], "PPO");
  EXPECT_EQ(std::stod(rows[0]["coupling_mean"]), 0.5);
  EXPECT_EQ(std::stod(rows[0]["coupling_std"]), std::sqrt(0.125));  // the same double back
  EXPECT_EQ(std::stod(rows[0]["action_fluctuation_std"]), std::sqrt(2.0));
  EXPECT_EQ(rows[1]["method"], "PPO+SAPPS");
  EXPECT_EQ(rows[1]["n"], "3");
  EXPECT_EQ(rows[1]["seeds"], "1 2 3");
  EXPECT_EQ(std::stod(rows[1]["return_mean"]), 12.0);
  EXPECT_EQ(rows[1]["steps"], "1600");
  EXPECT_EQ(rows[2]["coupling_std"], "");  // one seed
  EXPECT_EQ(std::stod(rows[2]["velocity"]), 500.0);
}

TEST(Report, RunFolderGivenDirectlyAndOverlappingFoldersCountOnce) {
  const std::string root = fresh_dir("t");
  write_standard_tree(root);
  const ReportTable t =
      build_report({root + "/runs/v50/sapps/seed2", root + "/runs/v50/sapps", root + "/runs/v50/sapps/seed2"}, {},
                   SAPPS_CONFIG_DIR);
  ASSERT_EQ(t.groups.size(), 1u);
  EXPECT_EQ(t.groups[0].n, 3);
  EXPECT_EQ(t.skipped.size(), 1u);
}

TEST(Report, ReferencesRunOnEachDistinctSeedWithTheFirstRunsConfig) {
  const std::string root = fresh_dir("t");
  write_standard_tree(root);
  ReportOptions o;
  o.references = {"flat", "shack-hartmann"};
  o.episodes = 4;
  std::vector<std::string> calls;
  o.evaluate = [&](const TrainConfig& c, uint64_t seed, const std::string& controller, int episodes) {
    EXPECT_EQ(episodes, 4);
    // The first run in path order of v50 is runs/v50/ppo/seed1.
    if (c.ao.atmosphere.velocity == 50.0) {
      EXPECT_EQ(c.regulariser.kind, "none");
    }
    calls.push_back(controller + std::to_string(seed));
    const double base = controller == "flat" ? 0.1 : 0.5;
    return ReportMetrics{base + 0.125 * double(seed), 0.0, double(seed), 0.0};
  };
  const ReportTable t = build_report({root}, o, SAPPS_CONFIG_DIR);
  EXPECT_EQ(calls, (std::vector<std::string>{"flat1", "flat2", "flat3", "shack-hartmann1", "shack-hartmann2",
                                             "shack-hartmann3", "flat7", "shack-hartmann7"}));
  ASSERT_EQ(t.references.size(), 4u);
  const ReportRow& flat = t.references[0];
  EXPECT_EQ(flat.experiment, kV50);
  EXPECT_EQ(flat.method, "flat mirror");
  EXPECT_TRUE(flat.reference);
  EXPECT_EQ(flat.n, 3);
  EXPECT_EQ(flat.episodes, 4);
  EXPECT_DOUBLE_EQ(flat.coupling.mean, 0.35);
  EXPECT_DOUBLE_EQ(flat.coupling.std, 0.125);
  EXPECT_EQ(flat.return_mean.mean, 2.0);
  EXPECT_EQ(t.references[1].method, "Shack–Hartmann");
  // Methods relative to their experiment's Shack–Hartmann row (v50: 0.5 + 0.125·{1,2,3} → 0.75).
  const ReportRow& s50 = find_row(t.groups, kV50, "PPO+SAPPS");
  EXPECT_DOUBLE_EQ(s50.of_shack_hartmann.mean, 0.625 / 0.75);
  EXPECT_DOUBLE_EQ(s50.of_shack_hartmann.std, 0.125 / 0.75);
  EXPECT_DOUBLE_EQ(find_row(t.groups, kV500, "PPO+CAPS").of_shack_hartmann.mean, 0.4 / 1.375);
  EXPECT_EQ(t.references[3].n, 1);
  EXPECT_TRUE(std::isnan(t.references[3].coupling.std));

  // In the Markdown each experiment's references follow its methods.
  const std::string md = report_markdown(t);
  const size_t sapps = md.find("| " + kV50 + " | PPO+SAPPS |");
  const size_t sh50 = md.find("| " + kV50 + " | Shack–Hartmann | 3 | 75.00 ± 12.50 |");
  const size_t caps = md.find("| " + kV500 + " | PPO+CAPS |");
  ASSERT_NE(sh50, std::string::npos) << md;
  EXPECT_LT(sapps, sh50);
  EXPECT_LT(sh50, caps);
  EXPECT_NE(md.find("| " + kV500 + " | flat mirror | 1 | 97.50 ± – |"), std::string::npos) << md;
  const nlohmann::json j = report_json(t);
  EXPECT_EQ(j["references"][0]["controller"], "flat");
  EXPECT_EQ(j["references"][0]["episodes"], 4);
  EXPECT_EQ(j["references"][0]["seeds"], nlohmann::json({1, 2, 3}));
}

bool throws_file_error_naming(const std::function<void()>& f, const std::string& name) {
  try {
    f();
  } catch (const FileError& e) {
    if (std::string(e.what()).find(name) != std::string::npos) return true;
    ADD_FAILURE() << e.what();
    return false;
  }
  return false;
}

TEST(Report, MissingFolderIsAFileError) {
  const std::string missing = fresh_dir("t") + "/nope";
  EXPECT_TRUE(throws_file_error_naming([&] { build_report({missing}, {}, SAPPS_CONFIG_DIR); }, missing));
}

TEST(Report, NoFinishedRunsIsAFileError) {
  const std::string root = fresh_dir("t");
  sapps::test::write_config(root + "/a/unfinished", "ao/v50/ppo");
  EXPECT_TRUE(throws_file_error_naming([&] { build_report({root}, {}, SAPPS_CONFIG_DIR); }, root));
  const std::string empty = fresh_dir("empty");
  EXPECT_TRUE(throws_file_error_naming([&] { build_report({empty}, {}, SAPPS_CONFIG_DIR); }, empty));
}

TEST(Report, MalformedResultIsAFileErrorNamingTheFile) {
  const std::string root = fresh_dir("t");
  write_standard_tree(root);
  const std::string file = root + "/runs/v50/ppo/seed2/result.json";
  sapps::test::write_text(file, "{\"test_coupling_mean\": 0.5,");
  EXPECT_TRUE(throws_file_error_naming([&] { build_report({root}, {}, SAPPS_CONFIG_DIR); }, file));
  sapps::test::write_text(file, "{\"test_coupling_mean\": \"high\"}");
  EXPECT_TRUE(throws_file_error_naming([&] { build_report({root}, {}, SAPPS_CONFIG_DIR); }, file));
  sapps::test::write_text(file, "[1, 2]");
  EXPECT_TRUE(throws_file_error_naming([&] { build_report({root}, {}, SAPPS_CONFIG_DIR); }, file));
}

TEST(Report, MeanStd) {
  EXPECT_TRUE(std::isnan(mean_std({}).mean));
  EXPECT_EQ(mean_std({3.0}).mean, 3.0);
  EXPECT_TRUE(std::isnan(mean_std({3.0}).std));
  EXPECT_EQ(mean_std({1.0, 3.0}).std, std::sqrt(2.0));
}

}  // namespace

namespace {

// MuJoCo runs: the experiment is the task (and the algorithm when not PPO); no classical references.
TEST(Report, MujocoRunsAreGroupedByTaskWithoutReferences) {
  const std::string root = sapps::test::fresh_dir("mj");
  const double nan = std::nan("");
  sapps::test::write_run(root + "/hc/ppo/s0", "mujoco/halfcheetah/ppo", {nan, 2, 1500, 0.25, 1000000, 200, 0});
  sapps::test::write_run(root + "/hc/ppo/s1", "mujoco/halfcheetah/ppo", {nan, 4, 1700, 0.75, 1000000, 210, 1});
  sapps::test::write_run(root + "/hc/sac/s0", "offpolicy/halfcheetah/sac", {nan, 1, 3000, 0.5, 1000000, 900, 0});
  ReportOptions options;
  options.references = {"flat"};
  options.evaluate = [](const TrainConfig&, uint64_t, const std::string&, int) -> ReportMetrics {
    ADD_FAILURE() << "no AO controller runs on a MuJoCo experiment";
    return {};
  };
  const ReportTable t = build_report({root}, options, SAPPS_CONFIG_DIR);
  ASSERT_EQ(t.groups.size(), 2u);
  const ReportRow& ppo = find_row(t.groups, "mujoco halfcheetah", "PPO");
  EXPECT_EQ(ppo.n, 2);
  EXPECT_EQ(ppo.return_mean.mean, 1600.0);
  EXPECT_EQ(ppo.sm.mean, 0.5);
  EXPECT_EQ(find_row(t.groups, "mujoco halfcheetah sac", "SAC").n, 1);
  EXPECT_TRUE(t.references.empty());
}

}  // namespace

namespace {

// The stages of `sapps pipeline` folders (with pipeline.json) are experiments of their own, in stage
// order, even where two stages have the same config.
TEST(Report, PipelineStagesAreExperimentsOfTheirOwn) {
  const std::string root = sapps::test::fresh_dir("pipe");
  const double nan = std::nan("");
  for (int s = 0; s < 2; ++s) {
    const std::string p = root + "/qc_s" + std::to_string(s);
    sapps::test::write_run(p + "/1_sim", "quadcopter/sapps", {nan, 0.1, -21.0 - s, 0.01, 1000000, 20, uint64_t(s)});
    sapps::test::write_run(p + "/2_real", "quadcopter/sapps", {nan, 0.1, -23.0, 0.01, 10000, 20, uint64_t(s + 1)});
    sapps::test::write_run(p + "/3_sim_again", "quadcopter/sapps", {nan, 0.1, -20.0, 0.01, 1000000, 20, uint64_t(s + 2)});
    std::ofstream(p + "/pipeline.json") << "{}\n";
  }
  sapps::test::write_run(root + "/alone", "quadcopter/sapps", {nan, 0.1, -30.0, 0.01, 1000000, 20, 0});
  ReportOptions options;
  const ReportTable t = build_report({root}, options, SAPPS_CONFIG_DIR);
  ASSERT_EQ(t.groups.size(), 4u);
  EXPECT_EQ(t.groups[0].experiment, "pipeline 1_sim: quadcopter");
  EXPECT_EQ(t.groups[1].experiment, "pipeline 2_real: quadcopter");
  EXPECT_EQ(t.groups[2].experiment, "pipeline 3_sim_again: quadcopter");
  EXPECT_EQ(t.groups[3].experiment, "quadcopter");
  EXPECT_EQ(t.groups[0].n, 2);
  EXPECT_EQ(t.groups[0].return_mean.mean, -21.5);
  EXPECT_EQ(t.groups[3].return_mean.mean, -30.0);
}

}  // namespace
