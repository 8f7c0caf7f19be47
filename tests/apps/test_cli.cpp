// The `sapps` command line: one JSON object on the last line, exit code 2 for bad input.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "tests/support/cli_run.hpp"

namespace {

using sapps::test::CliRun;
CliRun run(const std::string& args) { return sapps::test::run_cli(args); }

const std::string kData = std::string(SAPPS_TEST_DATA) + "/ao-reference/";

double rel(double a, double b) { return std::fabs(a - b) / std::fabs(b); }

TEST(Cli, ProbeReproducesAFixtureCase) {
  const CliRun r = run("env probe --config thesis --flat --set atmosphere.screen_file=" + kData + "screen_101.npy");
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream in(kData + "screens.json");
  const auto ref = nlohmann::json::parse(in)["screens"][0]["cases"][0];
  ASSERT_EQ(ref["label"], "flat_mirror");
  EXPECT_LT(rel(r.last["coupling"], ref["coupling"]), 1e-9);
  EXPECT_LT(rel(r.last["reward"], ref["reward"]), 1e-9);
  for (int i = 0; i < 25; ++i) {
    EXPECT_LT(rel(r.last["obs_float64"][i], ref["obs_float64"][i]), 1e-9);
    EXPECT_EQ(r.last["obs"][i].get<double>(), ref["obs_float16"][i].get<double>());
  }
}

TEST(Cli, ProbeWithAction) {
  const CliRun r = run("env probe --config thesis --set atmosphere.enabled=false --action 0.5,-0.3,0.2,0,0.1,0,0,-0.2,0");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NEAR(r.last["coupling"].get<double>(), 0.753443, 1e-6);  // A§15.2 (float64 action, not float32)
  EXPECT_NEAR(r.last["dm_surface_std"].get<double>(), 4.4e-7, 1e-18);
}

void expect_bad_input(const std::string& args, const std::vector<std::string>& needles) {
  const CliRun r = run(args);
  EXPECT_EQ(r.code, 2) << args << "\n" << r.out;
  for (const auto& n : needles) EXPECT_NE(r.out.find(n), std::string::npos) << "missing '" << n << "' in:\n" << r.out;
  EXPECT_TRUE(r.last.is_object() && r.last.contains("error")) << r.out;
}

TEST(Cli, BadConfigExitsWithCode2NamingTheKey) {
  expect_bad_input("env probe --flat --set atmosphere.r00=0.1", {"atmosphere.r00", "atmosphere.r0"});
  expect_bad_input("env probe --flat --set atmosphere.r0=-1", {"atmosphere.r0", "> 0"});
  expect_bad_input("env probe --flat --set atmosphere.enabled=maybe", {"atmosphere.enabled"});
  expect_bad_input("env probe --flat --set atmosphere.mode=windy", {"atmosphere.mode", "quasi_static"});
  expect_bad_input("env probe --flat --set sim.precision=float8", {"sim.precision", "float32"});
  expect_bad_input("env probe --flat --config nosuchpreset", {"thesis", "physical"});
  expect_bad_input("baseline --controller magic --screens 2", {"magic"});
}

TEST(Cli, BadActionsExitWithCode2NamingIndexAndValue) {
  expect_bad_input("env probe --set atmosphere.enabled=false --action 0,0,nan,0,0,0,0,0,0", {"action[2]", "nan"});
  expect_bad_input("env probe --set atmosphere.enabled=false --action 0,0,0,inf,0,0,0,0,0", {"action[3]", "inf"});
  expect_bad_input("env probe --set atmosphere.enabled=false --action 0,0,0", {"3 values", "expected 9"});
  expect_bad_input("env probe --set atmosphere.enabled=false --action 0,x,0,0,0,0,0,0,0", {"'x'"});
}

TEST(Cli, MalformedScreenFileExitsWithCode2) {
  const std::string dir = testing::TempDir();
  {
    std::ofstream f(dir + "/not_npy.npy");
    f << "definitely not numpy";
  }
  expect_bad_input("env probe --flat --set atmosphere.screen_file=" + dir + "/not_npy.npy", {"not_npy.npy", "magic"});
  {
    // A valid .npy of the wrong shape.
    std::ifstream in(kData + "screen_101.npy", std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    const size_t pos = bytes.find("(240, 240)");
    ASSERT_NE(pos, std::string::npos);
    bytes.replace(pos, 10, "(480, 120)");
    std::ofstream f(dir + "/wrong_shape.npy", std::ios::binary);
    f << bytes;
  }
  expect_bad_input("env probe --flat --set atmosphere.screen_file=" + dir + "/wrong_shape.npy", {"(240, 240)"});
  {
    std::ifstream in(kData + "screen_101.npy", std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    bytes.resize(bytes.size() - 100);
    std::ofstream f(dir + "/truncated.npy", std::ios::binary);
    f << bytes;
  }
  expect_bad_input("env probe --flat --set atmosphere.screen_file=" + dir + "/truncated.npy", {"truncated"});
  expect_bad_input("env probe --flat --set atmosphere.screen_file=/no/such/file.npy", {"/no/such/file.npy"});
}

TEST(Cli, BaselineAndBenchPrintTheirFields) {
  const CliRun b = run("baseline --config thesis --controller shack-hartmann --screens 3 --seed 1");
  ASSERT_EQ(b.code, 0) << b.out;
  for (const char* k : {"coupling_mean", "coupling_std", "coupling_p10", "coupling_p50", "coupling_p90", "n"})
    EXPECT_TRUE(b.last.contains(k)) << k;
  EXPECT_EQ(b.last["n"], 3);
  const CliRun e = run("bench env --config thesis --steps 20 --warmup 2 --set sim.precision=float32");
  ASSERT_EQ(e.code, 0) << e.out;
  for (const char* k : {"us_per_step_median", "us_per_step_p90", "steps_per_s"}) EXPECT_GT(e.last[k].get<double>(), 0) << k;
}

TEST(Cli, RenderWritesPngImages) {
  const std::string dir = testing::TempDir() + "/render";
  const CliRun r = run("render --config thesis --out " + dir);
  ASSERT_EQ(r.code, 0) << r.out;
  for (const char* f : {"phase.png", "focal_plane.png", "detector.png"}) {
    std::ifstream in(dir + "/" + f, std::ios::binary);
    char sig[8] = {};
    in.read(sig, 8);
    EXPECT_EQ(std::string(sig + 1, 3), "PNG") << f;
  }
}

TEST(Cli, DemoTrainsTheStudentAndComparesWithFlatShackHartmannAndOracle) {
  // The embedded default, shortened to a few hundred steps with a small network so that the test stays fast.
  const std::string dir = testing::TempDir() + "/sapps_demo_test";
  std::filesystem::remove_all(dir);
  const CliRun r = run("demo --out " + dir +
                       " --set imitation.clone_steps=400 --set imitation.rounds=1 --set imitation.round_steps=400"
                       " --set train.total_steps=3200 --set network.hidden=16 --set eval.episodes=4 --set train.envs=10");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_GT(r.last["student"]["coupling_mean"].get<double>(), 0);
  EXPECT_GE(r.last["student"]["action_fluctuation"].get<double>(), 0);
  EXPECT_EQ(r.last["student"]["steps"].get<int>(), 800);
  EXPECT_GT(r.last["shack-hartmann"]["coupling_mean"].get<double>(), r.last["flat"]["coupling_mean"].get<double>());
  EXPECT_GT(r.last["oracle"]["coupling_mean"].get<double>(), r.last["flat"]["coupling_mean"].get<double>());
  EXPECT_EQ(run("demo --out " + dir + " --set train.total_steps=-1").code, 2);
  std::filesystem::remove_all(dir);
}

}  // namespace
