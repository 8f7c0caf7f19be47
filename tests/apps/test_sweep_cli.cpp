// `sapps sweep`: deterministic expansion, the local process pool (each run once, finished runs skipped
// on a rerun), the Slurm array script (bash -n, and its tasks run with SLURM_ARRAY_TASK_ID set: there
// is no Slurm daemon in CI), and bad grids refused before anything runs.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "tests/support/cli_run.hpp"
#include "tests/support/run_dirs.hpp"

namespace {

using sapps::test::run_cli;
namespace fs = std::filesystem;

std::string fresh_dir(const std::string& name) { return sapps::test::fresh_dir("sweep_" + name); }

const std::string kQuick = " --config quadcopter/ppo --set train.total_steps=10000 --seeds 0-1 --set-grid ppo.lr=5e-4,1e-3";

int shell(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(Sweep, LocalPoolRunsEachRunOnceAndSkipsFinishedOnes) {
  const std::string out = fresh_dir("local");
  const auto r = run_cli("sweep" + kQuick + " --out " + out + " --local -j 2");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(r.last["runs"], 4);
  EXPECT_EQ(r.last["ran"], 4);
  EXPECT_TRUE(r.last["failed"].empty()) << r.out;
  for (const char* d : {"ppo.lr=5e-4/s0", "ppo.lr=5e-4/s1", "ppo.lr=1e-3/s0", "ppo.lr=1e-3/s1"})
    EXPECT_TRUE(fs::is_regular_file(out + "/" + d + "/result.json")) << d;
  const auto again = run_cli("sweep" + kQuick + " --out " + out + " --local -j 2");
  ASSERT_EQ(again.code, 0) << again.out;
  EXPECT_EQ(again.last["finished_before"], 4);
  EXPECT_EQ(again.last["ran"], 0);
  // The report aggregates the finished runs, one row per grid point (sorted by name) over the seeds.
  const auto rep = run_cli("report " + out);
  ASSERT_EQ(rep.code, 0) << rep.out;
  ASSERT_EQ(rep.last["groups"].size(), 2u) << rep.out;
  EXPECT_EQ(rep.last["groups"][0]["experiment"], "sweep ppo.lr=1e-3: quadcopter");
  EXPECT_EQ(rep.last["groups"][1]["experiment"], "sweep ppo.lr=5e-4: quadcopter");
  EXPECT_EQ(rep.last["groups"][0]["n"], 2);
}

TEST(Sweep, SlurmArrayScriptRunsTheTaskItsIndexNames) {
  const std::string out = fresh_dir("slurm");
  const auto r = run_cli("sweep" + kQuick + " --out " + out + " --slurm --cpus-per-task 4 --time 01:00:00");
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string script = r.last["sbatch"];
  EXPECT_EQ(shell("bash -n " + script), 0);
  std::ifstream in(script);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("#SBATCH --array=0-3\n"), std::string::npos);
  EXPECT_NE(text.find("#SBATCH --cpus-per-task=4\n"), std::string::npos);
  EXPECT_NE(text.find("#SBATCH --time=01:00:00\n"), std::string::npos);
  // Task 2 is lr 1e-3, seed 0 (the grid's first key varies slowest, seeds fastest).
  EXPECT_EQ(shell("SLURM_ARRAY_TASK_ID=2 bash " + script + " > " + out + "/task2.log 2>&1"), 0);
  EXPECT_TRUE(fs::is_regular_file(out + "/ppo.lr=1e-3/s0/result.json"));
  EXPECT_FALSE(fs::exists(out + "/ppo.lr=5e-4/s0"));
  EXPECT_EQ(shell("SLURM_ARRAY_TASK_ID=2 bash " + script + " | grep -q 'done already'"), 0);
  EXPECT_EQ(shell("SLURM_ARRAY_TASK_ID=9 bash " + script + " 2> /dev/null"), 2);
  EXPECT_NE(shell("bash " + script + " 2> /dev/null"), 0);  // no task index
  const auto rep = run_cli("report " + out);  // whatever finished
  ASSERT_EQ(rep.code, 0) << rep.out;
  EXPECT_EQ(rep.last["groups"][0]["n"], 1);
}

TEST(Sweep, BadInputIsRefusedBeforeAnythingRuns) {
  const std::string out = fresh_dir("bad");
  const auto key = run_cli("sweep --config quadcopter/ppo --set-grid ppo.lrr=1,2 --out " + out);
  EXPECT_EQ(key.code, 2);
  EXPECT_EQ(key.last["key"], "ppo.lrr") << key.out;
  const auto value = run_cli("sweep --config quadcopter/ppo --set-grid ppo.lr=1e-3,7 --out " + out);
  EXPECT_EQ(value.code, 2);
  EXPECT_EQ(value.last["key"], "ppo.lr") << value.out;
  const auto seeds = run_cli("sweep --config quadcopter/ppo --seeds 3-1 --out " + out);
  EXPECT_EQ(seeds.code, 2);
  EXPECT_EQ(seeds.last["key"], "--seeds") << seeds.out;
  EXPECT_FALSE(fs::exists(out + "/sweep.json"));
}

}  // namespace
