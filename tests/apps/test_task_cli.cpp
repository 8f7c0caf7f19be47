// The toy task, added through the task registry alone, through the binary: trained from the CLI
// (its return rises from the untrained policy's), its env stepped by `sapps env rollout` and timed by
// `sapps bench env`.
#include <gtest/gtest.h>

#include "tests/support/cli_run.hpp"
#include "tests/support/run_dirs.hpp"

namespace sapps {
namespace {

TEST(TaskCli, TheToyTaskTrainsFromTheCli) {
  const std::string dir = test::fresh_dir("toy_cli");
  const test::CliRun r = test::run_cli("train --config toy/reach/ppo --seed 0 --out " + dir);
  ASSERT_EQ(r.code, 0) << r.out;
  const auto records = test::read_records(dir, true);
  ASSERT_EQ(records.size(), 11u);  // epoch 0 (before training) and 10 epochs
  const double before = records.front()["test_return"], after = records.back()["test_return"];
  EXPECT_LT(before, -40.0);
  EXPECT_GT(after, -25.0);  // it learned to reach its targets
  EXPECT_EQ(r.last["test_return"], after);
  // The same seed and threads give the same records.
  const std::string again = test::fresh_dir("toy_cli_again");
  ASSERT_EQ(test::run_cli("train --config toy/reach/ppo --seed 0 --out " + again).code, 0);
  EXPECT_EQ(test::read_records(again, true), records);
}

TEST(TaskCli, TheToyEnvPresetWorksWithTheEnvCommands) {
  const test::CliRun bench = test::run_cli("bench env --config toy/reach --steps 200 --warmup 10");
  ASSERT_EQ(bench.code, 0) << bench.out;
  EXPECT_EQ(bench.last["dims"], 2);
  EXPECT_GT(bench.last["steps_per_s"].get<double>(), 0);
  const test::CliRun plant = test::run_cli("bench env --config plant/none");
  EXPECT_EQ(plant.code, 2) << plant.out;
}

}  // namespace
}  // namespace sapps
