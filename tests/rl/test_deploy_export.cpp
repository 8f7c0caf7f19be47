// `sapps export` of a trained checkpoint: the runtime of deploy/ (no LibTorch) gives LibTorch's
// actions within 1e-5 along real episodes, stacking the frames itself; `sapps bench policy` and
// `sapps run` on the file; refusals.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iostream>

#include "deploy/policy.hpp"
#include "exp/train_envs.hpp"
#include "exp/train_run.hpp"
#include "tests/support/cli_run.hpp"
#include "tests/support/run_dirs.hpp"

namespace {

using sapps::test::run_cli;
namespace fs = std::filesystem;

std::string fresh_dir(const std::string& name) { return sapps::test::fresh_dir("deploy_" + name); }

// A short AO run of the thesis env (H = 40): the exported actor has every part of the real one.
const std::string kTinyAo =
    " --config ao/v50/sapps --set train.envs=4 --set ppo.steps_per_collect=40 --set train.steps_per_epoch=80"
    " --set train.total_steps=160 --set ppo.batch_size=20 --set ppo.repeat_per_collect=2 --set network.hidden=40"
    " --set eval.episodes=2 --set ppo.lr=1e-3";

// Runs `episodes` episodes with the LibTorch policy on the frame-stacked env and the runtime on the
// raw env side by side; returns the largest |difference| of the means and the largest |mean|.
std::pair<double, double> largest_difference(const std::string& checkpoint, const std::string& policy_file, int episodes) {
  using namespace sapps;
  const TrainConfig c = checkpoint_config(checkpoint, SAPPS_CONFIG_DIR);
  const TrainEnvs made(c);
  auto stacked = made.make(0, 11);
  auto raw = made.make_unstacked(0, 11);
  const int S = stacked->observation_space().size(), A = stacked->action_space().size();
  auto torch_policy = LoadedPolicy::load(checkpoint, S, A, make_ppo_run(c, 0));
  Policy runtime = Policy::load(policy_file);
  std::vector<double> s, o, mu;
  std::vector<double> action(static_cast<size_t>(A));
  Info info;
  Transition ts, tr;
  double worst = 0, largest = 0;
  for (int e = 0; e < episodes; ++e) {
    stacked->reset(100 + e, s, info);
    raw->reset(100 + e, o, info);
    runtime.reset();
    do {
      torch_policy->mean_actions(s, 1, mu);
      runtime.act(o.data(), action.data());
      for (int j = 0; j < A; ++j) {
        worst = std::max(worst, std::fabs(mu[j] - double(runtime.mean()[j])));
        largest = std::max(largest, std::fabs(mu[j]));
      }
      stacked->step(action, ts);
      raw->step(action, tr);
      if (e % 2 == 1) runtime.prepare();  // odd episodes as a control loop runs it
      s = ts.obs, o = tr.obs;
    } while (!tr.terminated && !tr.truncated);
  }
  return {worst, largest};
}

TEST(DeployExport, RuntimeGivesLibTorchsActions) {
  const std::string dir = fresh_dir("ao"), file = dir + "/policy.sapps";
  ASSERT_EQ(run_cli("train --seed 2 --out " + dir + kTinyAo).code, 0);
  const auto ex = run_cli("export --checkpoint " + dir + "/checkpoint.pt --out " + file);
  ASSERT_EQ(ex.code, 0) << ex.out;
  EXPECT_EQ(ex.last["kind"], "ao");
  EXPECT_EQ(ex.last["stack"], 7);
  EXPECT_EQ(ex.last["layers"], 8);
  const auto [ao_diff, ao_size] = largest_difference(dir + "/checkpoint.pt", file, 3);
  EXPECT_LT(ao_diff, 1e-5);
  EXPECT_GT(ao_size, 1e-2) << "means this small would make the comparison weak";
  std::cout << "AO: largest |Δμ| " << ao_diff << ", largest |μ| " << ao_size << "\n";

  const auto bench = run_cli("bench policy " + file + " --calls 2000");
  ASSERT_EQ(bench.code, 0) << bench.out;
  EXPECT_GT(bench.last["p50_us"].get<double>(), 0);
  EXPECT_GE(bench.last["p99_us"].get<double>(), bench.last["p50_us"].get<double>());
  EXPECT_EQ(bench.last["prepared"], true);
  EXPECT_GE(bench.last["step_p50_us"].get<double>(), bench.last["p50_us"].get<double>());
  EXPECT_TRUE(bench.last["step_p99_us"].is_number());

  const auto loop = run_cli("run --policy " + file + " --config ao/v50/sapps --rate-hz 500 --steps 200");
  ASSERT_EQ(loop.code, 0) << loop.out;
  EXPECT_EQ(loop.last["steps"], 200);
  EXPECT_EQ(loop.last["episodes"], 10);  // 20-step AO episodes
  EXPECT_NEAR(loop.last["achieved_rate_hz"].get<double>(), 500, 50);
  EXPECT_TRUE(loop.last["deadline_misses"].is_number());
  EXPECT_TRUE(loop.last["prepare_p50_us"].is_number());

  // A policy of another env is refused, naming the sizes.
  const auto other = run_cli("run --policy " + file + " --config quadcopter/ppo --steps 10");
  EXPECT_EQ(other.code, 2) << other.out;
  EXPECT_NE(other.out.find("reads 25 observations and acts on 9; this env has 2 and 1"), std::string::npos) << other.out;
  // A corrupt file is refused with the reason.
  std::string bytes;
  {
    std::ifstream in(file, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  bytes[bytes.size() / 2] ^= 1;
  std::ofstream(dir + "/corrupt.sapps", std::ios::binary) << bytes;
  const auto bad = run_cli("bench policy " + dir + "/corrupt.sapps");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.out.find("checksum mismatch"), std::string::npos) << bad.out;
}

TEST(DeployExport, MlpPolicyOfTheQuadcopter) {
  const std::string dir = fresh_dir("qc"), file = dir + "/policy.sapps";
  ASSERT_EQ(run_cli("train --config quadcopter/ppo --set train.total_steps=20000 --seed 1 --out " + dir).code, 0);
  ASSERT_EQ(run_cli("export --checkpoint " + dir + "/checkpoint.pt --out " + file).code, 0);
  const auto [diff, size] = largest_difference(dir + "/checkpoint.pt", file, 2);
  EXPECT_LT(diff, 1e-5);
  EXPECT_GT(size, 1e-2);
  std::cout << "quadcopter: largest |Δμ| " << diff << ", largest |μ| " << size << "\n";
}

// LipsNet actors: the runtime computes the combiner's Jacobian norm itself (format version 2).
TEST(DeployExport, LipsNetActorsGiveLibTorchsActions) {
  for (const char* kind : {"lipsnet_g", "lipsnet_l"}) {
    const std::string dir = fresh_dir(kind), file = dir + "/policy.sapps";
    ASSERT_EQ(run_cli("train --seed 2 --out " + dir + kTinyAo + " --set regulariser.kind=" + kind).code, 0);
    const auto ex = run_cli("export --checkpoint " + dir + "/checkpoint.pt --out " + file);
    ASSERT_EQ(ex.code, 0) << ex.out;
    EXPECT_EQ(ex.last["layers"], std::string(kind) == "lipsnet_l" ? 11 : 8) << kind;
    const auto [diff, size] = largest_difference(dir + "/checkpoint.pt", file, 2);
    EXPECT_LT(diff, 1e-5) << kind;
    EXPECT_GT(size, 1e-3) << kind;
    std::cout << kind << ": largest |Δμ| " << diff << ", largest |μ| " << size << "\n";
  }
}

// An integrator actor (network.mean_offset = last_action): the file is version 4 and the runtime
// adds the action it applied last, as LibTorch adds the state's newest action frame.
TEST(DeployExport, IntegratorActorGivesLibTorchsActions) {
  const std::string dir = fresh_dir("integrator"), file = dir + "/policy.sapps";
  ASSERT_EQ(run_cli("train --seed 2 --out " + dir + kTinyAo + " --set network.mean_offset=last_action").code, 0);
  const auto ex = run_cli("export --checkpoint " + dir + "/checkpoint.pt --out " + file);
  ASSERT_EQ(ex.code, 0) << ex.out;
  EXPECT_EQ(ex.last["mean_offset"], "last_action");
  EXPECT_EQ(sapps::read_policy_file(file).mean_offset, sapps::MeanOffset::last_action);
  const auto [diff, size] = largest_difference(dir + "/checkpoint.pt", file, 3);
  EXPECT_LT(diff, 1e-5);
  EXPECT_GT(size, 1e-2) << "the means include the applied actions";
  std::cout << "integrator: largest |Δμ| " << diff << ", largest |μ| " << size << "\n";
  // An mlp network cannot have one (its state holds no action history).
  const auto mlp = run_cli("train --config quadcopter/ppo --set train.total_steps=20000 --set network.mean_offset=last_action --out " +
                           fresh_dir("integrator_mlp"));
  EXPECT_EQ(mlp.code, 2) << mlp.out;
  EXPECT_NE(mlp.out.find("network.mean_offset"), std::string::npos) << mlp.out;
}

}  // namespace
