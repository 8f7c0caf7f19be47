// `sapps plot` and `sapps report --plot` on real (short) runs: a PNG is drawn by tools/plot_runs.py
// through /usr/bin/python3's matplotlib, and the report's markdown embeds it.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "tests/support/cli_run.hpp"

namespace {

using sapps::test::run_cli;
namespace fs = std::filesystem;

std::string read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

TEST(PlotCli, DrawsCurvesAndTheReportEmbedsThem) {
  const std::string out = testing::TempDir() + "/sapps_plot_runs";
  fs::remove_all(out);
  const auto sweep = run_cli("sweep --config quadcopter/sapps --set train.total_steps=20000 --seeds 0-1 --out " + out +
                             " --local -j 2");
  ASSERT_EQ(sweep.code, 0) << sweep.out;
  const std::string png = out + "/curves.png";
  const auto p = run_cli("plot " + out + " --out " + png + " --references none");
  ASSERT_EQ(p.code, 0) << p.out;
  const std::string bytes = read(png);
  ASSERT_GT(bytes.size(), 10000u);
  EXPECT_EQ(bytes.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_FALSE(fs::exists(png + ".report.json"));  // the temporary input is removed

  const auto r = run_cli("report " + out + " --out " + out + "/table --plot --references none");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(read(out + "/table.md").find("![learning curves: mean ± std over seeds](table.png)"), std::string::npos);
  EXPECT_GT(fs::file_size(out + "/table.png"), 10000u);
  EXPECT_EQ(run_cli("report " + out + " --plot").code, 2);  // --plot needs --out
}

// An imitation run's records carry arrays (the fit's error per action value): the report draws its
// curves; a record with another kind of value is refused, naming the line and the key.
TEST(PlotCli, ReportDrawsAnImitationRunAndRefusesRecordsOfOtherValues) {
  const std::string out = testing::TempDir() + "/sapps_plot_imitation";
  fs::remove_all(out);
  const auto t = run_cli("train --config ao/imitation/oracle --set train.envs=4 --set network.hidden=16 --set eval.episodes=2"
                         " --set imitation.clone_steps=200 --set imitation.rounds=1 --set imitation.round_steps=200"
                         " --set imitation.epochs=1 --set train.steps_per_epoch=200 --set train.total_steps=400 --seed 1 --out " +
                         out + "/run");
  ASSERT_EQ(t.code, 0) << t.out;
  ASSERT_NE(read(out + "/run/metrics.jsonl").find("\"loss_bc_per_action\":["), std::string::npos);
  const auto r = run_cli("report " + out + " --out " + out + "/table --plot --references none");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_GT(fs::file_size(out + "/table.png"), 10000u);
  std::string records = read(out + "/run/metrics.jsonl");
  records.replace(records.find("\"loss_bc_per_action\":["), 22, "\"loss_bc_per_action\":[\"x\",");
  std::ofstream(out + "/run/metrics.jsonl", std::ios::binary) << records;
  const auto bad = run_cli("report " + out + " --out " + out + "/table2 --plot --references none");
  EXPECT_EQ(bad.code, 2) << bad.out;
  EXPECT_NE(bad.last.value("error", "").find("line 1: 'loss_bc_per_action'"), std::string::npos) << bad.out;
}

}  // namespace
