#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/rng.hpp"
#include "rl/running_mean_std.hpp"

namespace sapps {
namespace {

TEST(RunningMeanStd, StartsAtMeanZeroVarOneCountZero) {
  const RunningMeanStd rms;
  EXPECT_EQ(rms.mean, 0.0);
  EXPECT_EQ(rms.var, 1.0);
  EXPECT_EQ(rms.count, 0.0);
}

// Batch {1, 2, 3, 4}: mean 2.5, var (2.25 + 0.25 + 0.25 + 2.25)/4 = 1.25. With count 0 the prior
// (0, 1) has no weight: the state becomes exactly (2.5, 1.25, 4).
// Batch {10, 12}: mean 11, var 1; delta = 8.5, total 6;
//   mean = 2.5 + 8.5·2/6 = 16/3;  M2 = 1.25·4 + 1·2 + 8.5²·4·2/6 = 7 + 578/6 = 310/3;  var = 155/9.
// Directly: {1, 2, 3, 4, 10, 12} has mean 32/6 = 16/3 and var 274/6 − (16/3)² = 155/9.
TEST(RunningMeanStd, TwoBatchesByHand) {
  RunningMeanStd rms;
  const std::vector<double> a = {1, 2, 3, 4}, b = {10, 12};
  rms.update(a.data(), a.size());
  EXPECT_EQ(rms.mean, 2.5);
  EXPECT_EQ(rms.var, 1.25);
  EXPECT_EQ(rms.count, 4.0);
  rms.update(b.data(), b.size());
  EXPECT_DOUBLE_EQ(rms.mean, 16.0 / 3.0);
  EXPECT_DOUBLE_EQ(rms.var, 155.0 / 9.0);
  EXPECT_EQ(rms.count, 6.0);
}

TEST(RunningMeanStd, EmptyBatchChangesNothing) {
  RunningMeanStd rms;
  rms.update(nullptr, 0);
  EXPECT_EQ(rms.mean, 0.0);
  EXPECT_EQ(rms.var, 1.0);
  EXPECT_EQ(rms.count, 0.0);
}

// Many batches of uneven sizes (one of a single sample) merge to the population mean and variance
// of their concatenation.
TEST(RunningMeanStd, MatchesTheDirectStatisticsOfTheConcatenation) {
  Rng rng(7);
  RunningMeanStd rms;
  std::vector<double> all;
  for (const size_t n : {size_t(400), size_t(1), size_t(37), size_t(1000), size_t(3)}) {
    std::vector<double> batch(n);
    for (auto& x : batch) x = 100.0 + 5.0 * rng.normal();  // a large mean tests for cancellation
    rms.update(batch.data(), n);
    all.insert(all.end(), batch.begin(), batch.end());
  }
  double mean = 0;
  for (const double x : all) mean += x;
  mean /= double(all.size());
  double var = 0;
  for (const double x : all) var += (x - mean) * (x - mean);
  var /= double(all.size());
  EXPECT_EQ(rms.count, double(all.size()));
  EXPECT_NEAR(rms.mean, mean, 1e-12 * std::abs(mean));
  EXPECT_NEAR(rms.var, var, 1e-11 * var);
  EXPECT_GT(var, 20.0);  // the samples really are spread (σ = 5)
}

}  // namespace
}  // namespace sapps
