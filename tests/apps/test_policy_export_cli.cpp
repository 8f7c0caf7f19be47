// `sapps export --weights f16` and `sapps eval-policy` through the binary (issue 12): a float16
// export is a version-3 file of about half the weight bytes, acts within 1e-3 of the float32 export
// on the same test episodes, and a bad --weights or a policy for another env is refused (exit 2).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "tests/support/cli_run.hpp"
#include "tests/support/tiny_ao_run.hpp"
#include "tests/support/run_dirs.hpp"

namespace {

using sapps::test::run_cli;
namespace fs = std::filesystem;

const std::string kTiny = sapps::test::kTinyAoRun + " --set train.total_steps=240 --seed 1";

// A finished tiny run's checkpoint, made once per process.
const std::string& checkpoint() {
  static const std::string path = [] {
    const std::string d = sapps::test::fresh_dir("policy_export_" + std::to_string(::getpid()));
    const auto r = run_cli("train" + kTiny + " --out " + d);
    EXPECT_EQ(r.code, 0) << r.out;
    return d + "/checkpoint.pt";
  }();
  return path;
}

std::string dir_of(const std::string& p) { return fs::path(p).parent_path().string(); }

TEST(PolicyExportCli, Float16ExportActsAsTheFloat32One) {
  const std::string d = dir_of(checkpoint());
  const auto f32 = run_cli("export --checkpoint " + checkpoint() + " --out " + d + "/f32.sapps");
  ASSERT_EQ(f32.code, 0) << f32.out;
  const auto f16 = run_cli("export --checkpoint " + checkpoint() + " --out " + d + "/f16.sapps --weights f16");
  ASSERT_EQ(f16.code, 0) << f16.out;
  EXPECT_EQ(f32.last["weights"], "f32");
  EXPECT_EQ(f16.last["weights"], "f16");
  EXPECT_EQ(2 * f16.last["weight_bytes"].get<int64_t>(), f32.last["weight_bytes"].get<int64_t>());
  EXPECT_LT(f16.last["bytes"].get<int64_t>(), f32.last["bytes"].get<int64_t>());
  std::ifstream in(d + "/f16.sapps", std::ios::binary);
  char head[12];
  in.read(head, 12);
  EXPECT_EQ(head[8], 3) << "format version 3";

  const auto cmp =
      run_cli("eval-policy --policy " + d + "/f16.sapps --reference " + d + "/f32.sapps --config ao/v50/sapps --episodes 3 --seed 1");
  ASSERT_EQ(cmp.code, 0) << cmp.out;
  EXPECT_EQ(cmp.last["episodes"], 3);
  EXPECT_EQ(cmp.last["steps"], 60);
  EXPECT_LE(cmp.last["action_error_max"].get<double>(), 1e-3);
  EXPECT_GT(cmp.last["mean_error_max"].get<double>(), 0.0) << "the weights were rounded";
  EXPECT_LE(std::abs(cmp.last["coupling_difference_points"].get<double>()), 0.1);
  EXPECT_TRUE(cmp.last["flat_coupling_mean"].is_number());
  // The float32 export flown alone gives the coupling it had as the reference.
  const auto alone = run_cli("eval-policy --policy " + d + "/f32.sapps --config ao/v50/sapps --episodes 3 --seed 1");
  ASSERT_EQ(alone.code, 0) << alone.out;
  EXPECT_EQ(alone.last["coupling_mean"], cmp.last["reference"]["coupling_mean"]);
  EXPECT_FALSE(alone.last.contains("action_error_max"));
}

TEST(PolicyExportCli, BadWeightsAndAnotherEnvAreRefused) {
  const std::string d = dir_of(checkpoint());
  const auto bad = run_cli("export --checkpoint " + checkpoint() + " --out " + d + "/bf16.sapps --weights bf16");
  EXPECT_EQ(bad.code, 2) << bad.out;
  EXPECT_EQ(bad.last.value("key", ""), "--weights") << bad.out;
  EXPECT_FALSE(fs::exists(d + "/bf16.sapps"));
  ASSERT_EQ(run_cli("export --checkpoint " + checkpoint() + " --out " + d + "/p.sapps").code, 0);
  const auto other = run_cli("eval-policy --policy " + d + "/p.sapps --config mujoco/halfcheetah/ppo --episodes 1");
  EXPECT_EQ(other.code, 2) << other.out;
  EXPECT_NE(other.last.value("error", "").find("the policy reads"), std::string::npos) << other.out;
  const auto missing = run_cli("eval-policy --policy " + d + "/none.sapps --config ao/v50/sapps --episodes 1");
  EXPECT_EQ(missing.code, 2) << missing.out;
}

}  // namespace
