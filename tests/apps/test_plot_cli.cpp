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

}  // namespace
