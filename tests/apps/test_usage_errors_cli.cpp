// Every usage error, bad path and bad file through the binary: exit code 2 and a JSON line naming
// what is wrong (issue 11). Exit code 1 is left for real internal failures.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "tests/support/cli_run.hpp"
#include "tests/support/run_dirs.hpp"

namespace {

using sapps::test::run_cli;
namespace fs = std::filesystem;

std::string fresh_dir(const std::string& name) {
  return sapps::test::fresh_dir("usage_" + std::to_string(::getpid()) + "_" + name);
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

void expect_usage_error(const std::string& args, const std::string& key = "") {
  SCOPED_TRACE(args);
  const auto r = run_cli(args);
  EXPECT_EQ(r.code, 2) << r.out;
  ASSERT_TRUE(r.last.is_object()) << "no JSON line: " << r.out;
  EXPECT_TRUE(r.last.contains("error")) << r.out;
  if (!key.empty()) {
    EXPECT_EQ(r.last.value("key", ""), key) << r.out;
  }
}

TEST(UsageErrors, CommandLineParseErrorsPrintAJsonLine) {
  expect_usage_error("");
  expect_usage_error("no-such-command");
  expect_usage_error("env probe --no-such-option 1");
  expect_usage_error("train --config ao/v50/sapps", "--out");
  expect_usage_error("train --config ao/v50/sapps --seed abc --out " + fresh_dir("abc"), "--seed");
  expect_usage_error("env probe --config thesis --flat --action 0,0,0,0,0,0,0,0,0");
  expect_usage_error("eval");
  EXPECT_EQ(run_cli("train --help").code, 0);
}

TEST(UsageErrors, ATrailingOrDoubledCommaInAnActionNamesItsIndex) {
  for (const char* a : {"0,0,0,0,0,0,0,0,0,", "0,0,,0,0,0,0,0,0", ",0,0,0,0,0,0,0,0"}) {
    SCOPED_TRACE(a);
    const auto r = run_cli(std::string("env probe --config thesis --action ") + a);
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_TRUE(contains(r.last.value("error", ""), "--action value")) << r.out;
  }
  EXPECT_TRUE(contains(run_cli("env probe --config thesis --action 0,0,0,0,0,0,0,0,0,").last.value("error", ""), "value 9"));
}

TEST(UsageErrors, AFolderGivenAsAPolicyFileIsABadFile) {
  const std::string d = fresh_dir("policy_dir");
  fs::create_directories(d);
  const auto r = run_cli("bench policy " + d);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_TRUE(contains(r.last.value("error", ""), "folder")) << r.out;
}

// A finished tiny AO run's exported policy, for the `run` and `export` cases.
const std::string& exported_policy() {
  static const std::string file = [] {
    const std::string d = fresh_dir("policy_run");
    const auto r = run_cli(
        "train --config ao/v50/sapps --set train.envs=4 --set ppo.steps_per_collect=40 --set train.steps_per_epoch=40"
        " --set ppo.batch_size=20 --set ppo.repeat_per_collect=1 --set network.hidden=16 --set eval.episodes=1"
        " --set train.total_steps=40 --seed 1 --out " + d);
    EXPECT_EQ(r.code, 0) << r.out;
    const auto e = run_cli("export --checkpoint " + d + "/checkpoint.pt --out " + d + "/policy.sapps");
    EXPECT_EQ(e.code, 0) << e.out;
    return d + "/policy.sapps";
  }();
  return file;
}

TEST(UsageErrors, ExportToADeviceWritesInPlaceAndNeverReplacesTheNode) {
  const std::string ckpt = fs::path(exported_policy()).parent_path() / "checkpoint.pt";
  const auto r = run_cli("export --checkpoint " + ckpt + " --out /dev/full");
  EXPECT_EQ(r.code, 2) << r.out;  // /dev/full: no space left on the device
  EXPECT_TRUE(contains(r.last.value("error", ""), "/dev/full")) << r.out;
  struct stat st {};
  ASSERT_EQ(::stat("/dev/full", &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode)) << "/dev/full was replaced by a regular file";
  EXPECT_EQ(run_cli("export --checkpoint " + ckpt + " --out /dev/null").code, 0);
  ASSERT_EQ(::stat("/dev/null", &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));
}

TEST(UsageErrors, ControlLoopRefusesARateThatWouldHangAndAnotherActionBox) {
  const std::string policy = exported_policy();
  const auto slow = run_cli("run --policy " + policy + " --config ao/v50/sapps --rate-hz 1e-9 --steps 2");
  EXPECT_EQ(slow.code, 2) << slow.out;
  EXPECT_EQ(slow.last.value("key", ""), "--rate-hz") << slow.out;
  const auto box = run_cli("run --policy " + policy + " --config ao/v50/sapps --set action.bound=0.5 --steps 2");
  EXPECT_EQ(box.code, 2) << box.out;
  EXPECT_TRUE(contains(box.last.value("error", ""), "box")) << box.out;
  const auto ok = run_cli("run --policy " + policy + " --config ao/v50/sapps --steps 5 --rate-hz 1000");
  EXPECT_EQ(ok.code, 0) << ok.out;
}

TEST(UsageErrors, PlotRefusesAGarbageMetricsLogNamingTheLine) {
  const std::string d = fresh_dir("plot_garbage");
  const auto r = run_cli("train --config quadcopter/ppo --set train.total_steps=2000 --set train.steps_per_epoch=1000"
                         " --set eval.episodes=1 --seed 0 --out " + d + "/run");
  ASSERT_EQ(r.code, 0) << r.out;
  std::ofstream(d + "/run/metrics.jsonl", std::ios::app) << "{\"epoch\": 9, \"steps\": \"lots\"}\n";
  const auto p = run_cli("plot " + d + " --references none --out " + d + "/curves.png");
  EXPECT_EQ(p.code, 2) << p.out;
  EXPECT_TRUE(contains(p.last.value("error", ""), "metrics.jsonl: line 4")) << p.out;
  EXPECT_FALSE(fs::exists(d + "/curves.png"));
}

}  // namespace

namespace {

// A .npy screen whose header names 'shape' twice (numpy would take the last) is refused with its offset.
TEST(UsageErrors, ANpyScreenWithADuplicateHeaderKeyIsRefusedNamingTheByte) {
  const std::string d = fresh_dir("npy_dup");
  fs::create_directories(d);
  std::string header = "{'descr': '<f8', 'fortran_order': False, 'shape': (4, 4), 'shape': (2, 8), }";
  while ((10 + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::string file = std::string("\x93NUMPY\x01\x00", 8);
  file += char(header.size() & 0xFF), file += char(header.size() >> 8);
  file += header + std::string(16 * 8, '\0');
  std::ofstream(d + "/dup.npy", std::ios::binary) << file;
  const auto r = run_cli("env probe --config thesis --flat --set atmosphere.screen_file=" + d + "/dup.npy");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_TRUE(contains(r.last.value("error", ""), "shape")) << r.out;
  EXPECT_TRUE(contains(r.last.value("error", ""), "byte")) << r.out;
}

}  // namespace
