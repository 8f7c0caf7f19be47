// `sapps train` / `sapps eval` through the binary: bad configs exit 2, the same seed gives the same
// logs, and a run killed with SIGKILL then resumed ends with the same result as an uninterrupted one.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "tests/support/cli_run.hpp"
#include "tests/support/tiny_ao_run.hpp"
#include "tests/support/run_dirs.hpp"
#include "tests/support/tfevents_reader.hpp"

namespace {

using sapps::test::run_cli;
namespace fs = std::filesystem;

// A tiny AO run of the thesis env (4 envs, H = 16): seconds, not hours.
const std::string kTiny = sapps::test::kTinyAoRun;

std::string fresh_dir(const std::string& name) { return sapps::test::fresh_dir("train_cli_" + name); }

// metrics.jsonl without the timing fields.
std::vector<nlohmann::json> records(const std::string& dir) { return sapps::test::read_records(dir, true); }

nlohmann::json without_timing(nlohmann::json j) {
  for (const char* k : {"wall_s", "steps_per_s", "resumed_from_epoch"}) j.erase(k);
  return j;
}

TEST(TrainCli, BadConfigExitsTwoNamingTheKey) {
  const auto r = run_cli("train --config ao/v50/sapps --set ppo.lr=7 --out " + fresh_dir("bad"));
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_EQ(r.last.value("key", ""), "ppo.lr") << r.out;
  const auto u = run_cli("train --config ao/v50/nope --out " + fresh_dir("bad2"));
  EXPECT_EQ(u.code, 2) << u.out;
  const auto s = run_cli("train --config ao/v50/sapps --set regulariser.kind=magic --out " + fresh_dir("bad3"));
  EXPECT_EQ(s.code, 2) << s.out;
  EXPECT_NE(s.out.find("sapps"), std::string::npos) << "the allowed values are listed";
}

TEST(TrainCli, SameSeedSameLogsAndEvalReadsTheCheckpoint) {
  const std::string a = fresh_dir("a"), b = fresh_dir("b");
  const auto ra = run_cli("train" + kTiny + " --set train.total_steps=240 --seed 3 --out " + a);
  ASSERT_EQ(ra.code, 0) << ra.out;
  const auto rb = run_cli("train" + kTiny + " --set train.total_steps=240 --seed 3 --out " + b);
  ASSERT_EQ(rb.code, 0) << rb.out;
  EXPECT_EQ(records(a), records(b));
  EXPECT_EQ(records(a).size(), 4u);  // epochs 0..3
  EXPECT_EQ(without_timing(ra.last), without_timing(rb.last));
  for (const char* k : {"test_coupling_mean", "test_action_fluctuation", "test_return", "steps", "wall_s", "steps_per_s"})
    EXPECT_TRUE(ra.last.contains(k)) << k;
  // A second run into the same folder without --resume is refused rather than mixed in.
  EXPECT_EQ(run_cli("train" + kTiny + " --set train.total_steps=240 --seed 3 --out " + a).code, 2);
  const auto ev = run_cli("eval --checkpoint " + a + "/checkpoint.pt --seed 3");
  ASSERT_EQ(ev.code, 0) << ev.out;
  EXPECT_DOUBLE_EQ(ev.last["coupling_mean"].get<double>(), ra.last["test_coupling_mean"].get<double>());
  EXPECT_TRUE(ev.last["flat_coupling_mean"].is_number());
  EXPECT_EQ(run_cli("eval --checkpoint " + a + "/metrics.csv").code, 2);
}

// A run trained and tested on one shared screen, evaluated by `sapps eval --set` on 4 screens it never
// saw: the test conditions change, the checkpoint's networks do not; other keys are refused.
TEST(TrainCli, EvalOnOtherTestScreens) {
  const std::string a = fresh_dir("shared");
  const auto ra = run_cli("train" + kTiny + " --set train.total_steps=160 --set atmosphere.screens=shared "
                          "--set eval.seed_offset=0 --seed 6 --out " + a);
  ASSERT_EQ(ra.code, 0) << ra.out;
  const std::string ckpt = " --checkpoint " + a + "/checkpoint.pt --seed 6";
  const auto same = run_cli("eval" + ckpt);
  ASSERT_EQ(same.code, 0) << same.out;
  EXPECT_DOUBLE_EQ(same.last["coupling_mean"].get<double>(), ra.last["test_coupling_mean"].get<double>());
  const auto other = run_cli("eval" + ckpt + " --set eval.seed_offset=1000000007 --set atmosphere.screens=per_env");
  ASSERT_EQ(other.code, 0) << other.out;
  EXPECT_NE(other.last["flat_coupling_mean"].get<double>(), same.last["flat_coupling_mean"].get<double>());
  EXPECT_NE(other.last["coupling_mean"].get<double>(), same.last["coupling_mean"].get<double>());
  EXPECT_EQ(other.last["overrides"].size(), 2u);
  // The same overrides give the same figures.
  EXPECT_EQ(run_cli("eval" + ckpt + " --set eval.seed_offset=1000000007 --set atmosphere.screens=per_env").last, other.last);
  // Shorter test episodes from the same seeded resets: the mean over their first steps (a profile of
  // the episode by differences), repeatable.
  const auto first = run_cli("eval" + ckpt + " --set episode.steps=1");
  ASSERT_EQ(first.code, 0) << first.out;
  EXPECT_NE(first.last["coupling_mean"].get<double>(), same.last["coupling_mean"].get<double>());
  EXPECT_EQ(run_cli("eval" + ckpt + " --set episode.steps=1").last, first.last);
  ASSERT_TRUE(first.last.contains("sm"));
  EXPECT_TRUE(first.last["sm"].is_null());  // no frequency axis in one step
  EXPECT_TRUE(same.last["sm"].is_number());
  const auto refused = run_cli("eval" + ckpt + " --set network.hidden=32");
  EXPECT_EQ(refused.code, 2) << refused.out;
  EXPECT_EQ(refused.last.value("key", ""), "network.hidden") << refused.out;
}

// Teacher–student (train.algorithm = imitation): behaviour cloning then DAgger rounds, one record per
// round over growing data, repeatable, saved as a PPO checkpoint that `sapps eval` reads and a PPO run
// continues from (--init-from); it needs the AO oracle and no regulariser.
TEST(TrainCli, ImitationClonesTheOracleIntoAPpoCheckpoint) {
  const std::string tiny = " --config ao/imitation/oracle --set train.envs=4 --set network.hidden=16 --set eval.episodes=2"
                           " --set imitation.clone_steps=200 --set imitation.rounds=2 --set imitation.round_steps=200"
                           " --set imitation.epochs=2 --set train.steps_per_epoch=200 --set train.total_steps=600 --seed 2";
  const std::string a = fresh_dir("imitation_a"), b = fresh_dir("imitation_b");
  const auto ra = run_cli("train" + tiny + " --out " + a);
  ASSERT_EQ(ra.code, 0) << ra.out;
  ASSERT_EQ(run_cli("train" + tiny + " --out " + b).code, 0);
  const auto rec = records(a);
  ASSERT_EQ(rec.size(), 3u);  // behaviour cloning, then two DAgger rounds
  for (size_t r = 0; r < rec.size(); ++r) {
    EXPECT_EQ(rec[r]["dataset"], 200 * int(r + 1)) << r;
    EXPECT_GT(rec[r]["label_variance"].get<double>(), 0) << r;
    // Per action value (9 modes): the fit's error and the labels' variance; the pooled variance holds
    // the columns' variances and the spread of their means.
    ASSERT_EQ(rec[r]["loss_bc_per_action"].size(), 9u) << r;
    ASSERT_EQ(rec[r]["label_variance_per_action"].size(), 9u) << r;
    double error = 0, variance = 0;
    for (int j = 0; j < 9; ++j) {
      EXPECT_GE(rec[r]["loss_bc_per_action"][j].get<double>(), 0) << r;
      EXPECT_GE(rec[r]["label_variance_per_action"][j].get<double>(), 0) << r;
      error += rec[r]["loss_bc_per_action"][j].get<double>() / 9, variance += rec[r]["label_variance_per_action"][j].get<double>() / 9;
    }
    EXPECT_LE(variance, rec[r]["label_variance"].get<double>() * (1 + 1e-9)) << r;
    EXPECT_GT(variance, 0) << r;
    // Round 0 fits its 200 rows in one minibatch: the per-action errors average to that batch's loss.
    if (r == 0) {
      EXPECT_NEAR(error, rec[r]["loss_bc"].get<double>(), 1e-5 * rec[r]["loss_bc"].get<double>());
    }
    EXPECT_TRUE(rec[r]["test_coupling_mean"].is_number()) << r;
  }
  EXPECT_EQ(records(b), rec);
  const auto ev = run_cli("eval --checkpoint " + a + "/checkpoint.pt --seed 2");
  ASSERT_EQ(ev.code, 0) << ev.out;
  EXPECT_DOUBLE_EQ(ev.last["coupling_mean"].get<double>(), rec.back()["test_coupling_mean"].get<double>());
  // Flown through a pass, episode by episode beside the classical controllers (tools/pass_curve.py).
  const auto pass = run_cli("eval --checkpoint " + a + "/checkpoint.pt --seed 2 --episodes 6 --per-episode"
                            " --set atmosphere.mode=pass --set atmosphere.layers=3 --set pass.windows=3");
  ASSERT_EQ(pass.code, 0) << pass.out;
  ASSERT_EQ(pass.last["coupling_per_episode"].size(), 6u);
  double sum = 0;
  for (const auto& v : pass.last["coupling_per_episode"]) sum += v.get<double>();
  EXPECT_NEAR(sum / 6, pass.last["coupling_mean"].get<double>(), 1e-12);  // equal-length episodes
  for (const char* name : {"flat", "shack-hartmann", "oracle"}) EXPECT_EQ(pass.last["baselines"][name].size(), 6u) << name;
  ASSERT_EQ(pass.last["pass_windows"].size(), 3u);
  EXPECT_NEAR(pass.last["pass_windows"][1]["elevation"].get<double>(), 90.0, 1e-9);  // the middle window is overhead
  EXPECT_EQ(run_cli("eval --checkpoint " + a + "/checkpoint.pt --set dm.stroke=1").code, 2);
  const std::string ft = fresh_dir("imitation_finetune");
  const auto fine = run_cli("train --config ao/imitation/sapps --set train.envs=4 --set ppo.steps_per_collect=40"
                            " --set train.steps_per_epoch=80 --set ppo.batch_size=20 --set ppo.repeat_per_collect=2"
                            " --set network.hidden=16 --set eval.episodes=2 --set train.total_steps=80 --seed 2 --init-from " +
                            a + "/checkpoint.pt --out " + ft);
  ASSERT_EQ(fine.code, 0) << fine.out;
  EXPECT_DOUBLE_EQ(records(ft).front()["test_coupling_mean"].get<double>(), rec.back()["test_coupling_mean"].get<double>())
      << "epoch 0 of the fine-tuning tests the cloned actor";
  const auto sapps = run_cli("train" + tiny + " --set regulariser.kind=sapps --out " + fresh_dir("imitation_bad"));
  EXPECT_EQ(sapps.code, 2) << sapps.out;
  EXPECT_EQ(sapps.last.value("key", ""), "regulariser.kind");
}

// An integrator student (network.mean_offset = last_action: μ = a_{t−1} + the network's correction):
// it trains, repeats and evaluates as its records say; PPO continues from it only as an integrator,
// and a plain actor's checkpoint does not start an integrator run (the same tensors, another policy).
TEST(TrainCli, IntegratorStudentContinuesOnlyAsAnIntegrator) {
  const std::string tiny = " --config ao/imitation/oracle --set train.envs=4 --set network.hidden=16 --set eval.episodes=2"
                           " --set imitation.clone_steps=200 --set imitation.rounds=1 --set imitation.round_steps=200"
                           " --set imitation.epochs=2 --set train.steps_per_epoch=200 --set train.total_steps=400 --seed 4";
  const std::string integrator = " --set network.mean_offset=last_action";
  const std::string a = fresh_dir("integrator_a"), plain = fresh_dir("integrator_plain");
  ASSERT_EQ(run_cli("train" + tiny + integrator + " --out " + a).code, 0);
  ASSERT_EQ(run_cli("train" + tiny + " --out " + plain).code, 0);
  const auto rec = records(a);
  ASSERT_EQ(rec.size(), 2u);
  EXPECT_NE(rec.back()["test_coupling_mean"], records(plain).back()["test_coupling_mean"]) << "the offset changes the policy";
  const auto ev = run_cli("eval --checkpoint " + a + "/checkpoint.pt --seed 4");
  ASSERT_EQ(ev.code, 0) << ev.out;
  EXPECT_DOUBLE_EQ(ev.last["coupling_mean"].get<double>(), rec.back()["test_coupling_mean"].get<double>());
  const std::string ppo = "train --config ao/imitation/sapps --set train.envs=4 --set ppo.steps_per_collect=40"
                          " --set train.steps_per_epoch=80 --set ppo.batch_size=20 --set ppo.repeat_per_collect=2"
                          " --set network.hidden=16 --set eval.episodes=2 --set train.total_steps=80 --seed 4";
  const auto as_plain = run_cli(ppo + " --init-from " + a + "/checkpoint.pt --out " + fresh_dir("integrator_ft_plain"));
  EXPECT_EQ(as_plain.code, 2) << as_plain.out;
  EXPECT_NE(as_plain.out.find("network.mean_offset differs"), std::string::npos) << as_plain.out;
  const auto from_plain = run_cli(ppo + integrator + " --init-from " + plain + "/checkpoint.pt --out " + fresh_dir("integrator_ft_from_plain"));
  EXPECT_EQ(from_plain.code, 2) << from_plain.out;
  const std::string ft = fresh_dir("integrator_ft");
  const auto fine = run_cli(ppo + integrator + " --init-from " + a + "/checkpoint.pt --out " + ft);
  ASSERT_EQ(fine.code, 0) << fine.out;
  EXPECT_DOUBLE_EQ(records(ft).front()["test_coupling_mean"].get<double>(), rec.back()["test_coupling_mean"].get<double>())
      << "epoch 0 of the fine-tuning tests the cloned integrator";
}

// Fine-tuning a cloned actor with its own exploration and a critic fitted first: ppo.reset_log_std
// starts σ at network.log_std_init instead of the checkpoint's; during ppo.critic_warmup_steps the
// actor does not move (the same test coupling, σ untouched), after them it does.
TEST(TrainCli, FineTuningResetsSigmaAndWarmsTheCriticBeforeTheActorMoves) {
  const std::string a = fresh_dir("warmup_student");
  ASSERT_EQ(run_cli("train --config ao/imitation/oracle --set train.envs=4 --set network.hidden=16 --set eval.episodes=2"
                    " --set imitation.clone_steps=200 --set imitation.rounds=0 --set imitation.epochs=2"
                    " --set train.steps_per_epoch=200 --set train.total_steps=200 --seed 7 --out " + a)
                .code,
            0);
  const double cloned = records(a).back()["test_coupling_mean"].get<double>();
  const std::string ppo = "train --config ao/imitation/ppo --set train.envs=4 --set ppo.steps_per_collect=40"
                          " --set train.steps_per_epoch=80 --set ppo.batch_size=20 --set ppo.repeat_per_collect=2"
                          " --set network.hidden=16 --set eval.episodes=2 --set network.log_std_init=-3"
                          " --set ppo.critic_warmup_steps=80 --seed 7 --init-from " + a + "/checkpoint.pt";
  // The Gaussian policy's entropy over its 9 actions at log σ = p.
  auto entropy_at = [](double p) { return 9 * (0.5 + 0.5 * std::log(2 * M_PI) + p); };
  const std::string ft = fresh_dir("warmup_ft");
  const auto fine = run_cli(ppo + " --set train.total_steps=240 --set ppo.lr=1e-3 --set episode.flat_mirror_at_reset=true"
                                  " --set ppo.reset_log_std=true --out " + ft);
  ASSERT_EQ(fine.code, 0) << fine.out;
  const auto rec = records(ft);
  ASSERT_EQ(rec.size(), 4u);  // epoch 0 (the cloned actor), then 80, 160, 240 steps
  EXPECT_DOUBLE_EQ(rec[0]["test_coupling_mean"].get<double>(), cloned);
  EXPECT_DOUBLE_EQ(rec[1]["test_coupling_mean"].get<double>(), cloned) << "the first 80 steps train the critic alone";
  EXPECT_NEAR(rec[1]["entropy"].get<double>(), entropy_at(-3.0), 1e-5) << "σ from network.log_std_init, not trained yet";
  EXPECT_GT(rec[1]["loss_vf"].get<double>(), 0.0);
  EXPECT_NE(rec[3]["test_coupling_mean"].get<double>(), cloned) << "after the warm-up the actor moves";
  EXPECT_NE(rec[3]["entropy"].get<double>(), rec[1]["entropy"].get<double>()) << "and so does σ";
  // Without the reset, σ is the checkpoint's (the imitation preset's log σ = −0.5).
  const std::string kept = fresh_dir("warmup_kept");
  ASSERT_EQ(run_cli(ppo + " --set train.total_steps=80 --out " + kept).code, 0);
  EXPECT_NEAR(records(kept)[1]["entropy"].get<double>(), entropy_at(-0.5), 1e-5);
}

// A teacher dataset (rl/teacher_dataset.hpp): a run records all its data; another clones from the
// file alone or continues with DAgger rounds of its own; a damaged or foreign file is refused before
// anything is made, with the byte of the defect.
TEST(TrainCli, ImitationRecordsATeacherDatasetAndClonesFromIt) {
  const std::string tiny = " --config ao/imitation/oracle --set train.envs=4 --set network.hidden=16 --set eval.episodes=2"
                           " --set imitation.epochs=2 --set imitation.round_steps=200 --seed 3";
  const std::string a = fresh_dir("dataset_a"), file = fresh_dir("dataset_file") + ".sds";
  const auto ra = run_cli("train" + tiny + " --set imitation.clone_steps=200 --set imitation.rounds=1 --set imitation.record=" +
                          file + " --out " + a);
  ASSERT_EQ(ra.code, 0) << ra.out;
  ASSERT_TRUE(fs::is_regular_file(file));
  ASSERT_EQ(records(a).back()["dataset"], 400);
  // From the file alone: round 0 fits its 400 rows and nothing else.
  const std::string b = fresh_dir("dataset_b");
  const std::string from_file = tiny + " --set imitation.dataset=" + file + " --set imitation.clone_steps=0";
  const auto rb = run_cli("train" + from_file + " --set imitation.rounds=0 --out " + b);
  ASSERT_EQ(rb.code, 0) << rb.out;
  ASSERT_EQ(records(b).size(), 1u);
  EXPECT_EQ(records(b)[0]["dataset"], 400);
  EXPECT_EQ(records(b)[0]["steps"], 0);
  EXPECT_TRUE(records(b)[0]["test_coupling_mean"].is_number());
  // The file, then a DAgger round of this run's own.
  const std::string c = fresh_dir("dataset_c");
  ASSERT_EQ(run_cli("train" + from_file + " --set imitation.rounds=1 --out " + c).code, 0);
  EXPECT_EQ(records(c).back()["dataset"], 600);

  std::string bytes;
  {
    std::ifstream in(file, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  auto refused = [&](const std::string& damaged, const std::string& extra) {
    const std::string bad = fresh_dir("dataset_bad") + ".sds", out = fresh_dir("dataset_refused");
    std::ofstream(bad, std::ios::binary) << damaged;
    const auto r = run_cli("train" + tiny + " --set imitation.dataset=" + bad + " --set imitation.clone_steps=0" + extra +
                           " --out " + out);
    EXPECT_FALSE(fs::exists(out)) << "a refused run leaves no folder";
    return r;
  };
  std::string flipped = bytes;
  flipped[200] ^= 1;
  const auto corrupt = refused(flipped, "");
  EXPECT_EQ(corrupt.code, 2) << corrupt.out;
  EXPECT_EQ(corrupt.last.value("offset", -1), int64_t(bytes.size() - 4)) << corrupt.out;  // the checksum
  const auto cut = refused(bytes.substr(0, 100), "");
  EXPECT_EQ(cut.code, 2) << cut.out;
  EXPECT_EQ(cut.last.value("offset", -1), 100) << cut.out;
  // Recorded with 7 frames, read by a run that stacks 3: the state width at byte 32 disagrees.
  const auto foreign = refused(bytes, " --set env.stack=3");
  EXPECT_EQ(foreign.code, 2) << foreign.out;
  EXPECT_EQ(foreign.last.value("offset", -1), 32) << foreign.out;
  const auto missing = run_cli("train" + tiny + " --set imitation.dataset=/nonexistent.sds --out " + fresh_dir("dataset_missing"));
  EXPECT_EQ(missing.code, 2) << missing.out;
  const auto nowhere = run_cli("train" + tiny + " --set imitation.record=/nonexistent/d.sds --out " + fresh_dir("dataset_nowhere"));
  EXPECT_EQ(nowhere.code, 2) << nowhere.out;
  EXPECT_EQ(nowhere.last.value("key", ""), "imitation.record");
  const auto nothing = run_cli("train" + tiny + " --set imitation.clone_steps=0 --out " + fresh_dir("dataset_nothing"));
  EXPECT_EQ(nothing.code, 2) << nothing.out;
  EXPECT_EQ(nothing.last.value("key", ""), "imitation.clone_steps");
  fs::remove(file);
}

TEST(TrainCli, KilledThenResumedEndsAsUninterrupted) {
  const std::string whole = fresh_dir("whole"), killed = fresh_dir("killed");
  const std::string args = kTiny + " --set train.total_steps=800 --seed 4";
  const auto ref = run_cli("train" + args + " --out " + whole);
  ASSERT_EQ(ref.code, 0) << ref.out;

  fs::create_directories(killed);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string log = killed + "/stdout.txt";
    freopen(log.c_str(), "w", stdout);
    freopen(log.c_str(), "a", stderr);
    const std::string out = killed;
    std::vector<std::string> argv_s = {SAPPS_BINARY, "train"};
    std::istringstream in(args + " --out " + out);
    for (std::string w; in >> w;) argv_s.push_back(w);
    std::vector<char*> argv;
    for (auto& s : argv_s) argv.push_back(s.data());
    argv.push_back(nullptr);
    execv(SAPPS_BINARY, argv.data());
    _exit(127);
  }
  // Kill -9 once the second checkpoint is on disk (after epoch 2 of 10).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  bool killed_mid_run = false;
  while (std::chrono::steady_clock::now() < deadline) {
    if (records(killed).size() >= 3) {
      kill(pid, SIGKILL);
      killed_mid_run = true;
      break;
    }
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(killed_mid_run) << "the run ended before it could be killed";
  ASSERT_LT(records(killed).size(), 11u);
  const auto resumed = run_cli("train" + args + " --out " + killed + " --resume");
  ASSERT_EQ(resumed.code, 0) << resumed.out;
  EXPECT_GE(resumed.last["resumed_from_epoch"].get<int>(), 1);
  EXPECT_EQ(without_timing(resumed.last), without_timing(ref.last));
  EXPECT_EQ(records(killed), records(whole));
  // Resuming with another configuration is refused.
  const auto other = run_cli("train" + args + " --set ppo.lr=2e-3 --out " + killed + " --resume");
  EXPECT_EQ(other.code, 2) << other.out;
}

}  // namespace

namespace {

// A MuJoCo preset end to end, shortened: train, the same seed again, eval of the checkpoint.
TEST(TrainCli, MujocoPresetTrainsAndEvaluates) {
  const std::string a = fresh_dir("mj_a"), b = fresh_dir("mj_b");
  const std::string args =
      " --config mujoco/walker2d/sapps --set mujoco.max_episode_steps=100 --set ppo.steps_per_collect=256"
      " --set train.steps_per_epoch=512 --set train.total_steps=1024 --set eval.episodes=3 --seed 5 --out ";
  const auto ra = run_cli("train" + args + a);
  ASSERT_EQ(ra.code, 0) << ra.out;
  const auto rb = run_cli("train" + args + b);
  ASSERT_EQ(rb.code, 0) << rb.out;
  EXPECT_EQ(records(a), records(b));
  EXPECT_EQ(records(a).size(), 3u);  // epochs 0..2
  EXPECT_TRUE(ra.last["test_coupling_mean"].is_null());  // no coupling outside the AO env
  EXPECT_TRUE(ra.last["test_return"].is_number());
  EXPECT_EQ(ra.last["steps"].get<int64_t>(), 1024);
  std::ifstream cfg(a + "/config.toml");
  std::stringstream ss;
  ss << cfg.rdbuf();
  EXPECT_NE(ss.str().find("task = \"walker2d\""), std::string::npos);
  const auto ev = run_cli("eval --checkpoint " + a + "/checkpoint.pt --seed 5");
  ASSERT_EQ(ev.code, 0) << ev.out;
  EXPECT_DOUBLE_EQ(ev.last["return_mean"].get<double>(), ra.last["test_return"].get<double>());
  EXPECT_FALSE(ev.last.contains("flat_coupling_mean"));
}

// An off-policy preset end to end, shortened: train, eval of its checkpoint, no --resume.
TEST(TrainCli, OffPolicyPresetTrainsAndEvaluates) {
  const std::string a = fresh_dir("td3_a");
  const std::string args =
      " --config offpolicy/halfcheetah/td3_sapps --set mujoco.max_episode_steps=50 --set train.steps_per_epoch=300"
      " --set train.total_steps=600 --set offpolicy.learning_starts=200 --set offpolicy.batch_size=32"
      " --set offpolicy.hidden=32 --set eval.episodes=2 --seed 4 --out ";
  const auto r = run_cli("train" + args + a);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(records(a).size(), 3u);  // epochs 0..2
  EXPECT_EQ(r.last["steps"].get<int64_t>(), 600);
  const auto ev = run_cli("eval --checkpoint " + a + "/checkpoint.pt --seed 4");
  ASSERT_EQ(ev.code, 0) << ev.out;
  EXPECT_DOUBLE_EQ(ev.last["return_mean"].get<double>(), r.last["test_return"].get<double>());
  EXPECT_EQ(run_cli("train" + args + a + " --resume").code, 2);  // no exact resume for off-policy runs
}

// The quadcopter preset end to end, shortened: train, eval of its checkpoint, the [quadcopter] section stored.
TEST(TrainCli, QuadcopterPresetTrainsAndEvaluates) {
  const std::string a = fresh_dir("quad_a");
  const auto r = run_cli("train --config quadcopter/sapps --set train.total_steps=20000 --seed 2 --out " + a);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(records(a).size(), 3u);  // epochs 0..2
  EXPECT_TRUE(r.last["test_return"].is_number());
  const auto ev = run_cli("eval --checkpoint " + a + "/checkpoint.pt --seed 2");
  ASSERT_EQ(ev.code, 0) << ev.out;
  EXPECT_DOUBLE_EQ(ev.last["return_mean"].get<double>(), r.last["test_return"].get<double>());
  EXPECT_EQ(run_cli("train --config quadcopter/sapps --set quadcopter.dt=0 --out " + fresh_dir("quad_b")).code, 2);
}

// The quadcopter preset with the reference's settings learns to climb to 1 m and hold: hovering at the
// start height scores about −90, the best climb-and-hold about −21.
// The run's TensorBoard file holds one event per epoch record, with its numbers as scalars.
TEST(TrainCli, TensorBoardEventsMatchTheJsonl) {
  const std::string a = fresh_dir("tb");
  ASSERT_EQ(run_cli("train --config quadcopter/ppo --set train.total_steps=30000 --seed 3 --out " + a).code, 0);
  const auto events = sapps::test::read_tfevents(a + "/events.out.tfevents.sapps");
  const auto recs = records(a);
  ASSERT_EQ(events.size(), recs.size() + 1);  // the file_version event first
  EXPECT_EQ(events[0].file_version, "brain.Event:2");
  for (size_t k = 0; k < recs.size(); ++k) {
    EXPECT_EQ(events[k + 1].step, recs[k]["steps"].get<int64_t>());
    EXPECT_EQ(events[k + 1].scalars.at("test/return"), float(recs[k]["test_return"].get<double>()));
    if (k > 0) EXPECT_EQ(events[k + 1].scalars.at("loss/vf"), float(recs[k]["loss_vf"].get<double>()));
  }
}

// The reference's action fluctuation (R§6.1), logged per epoch beside sapps's executed-action
// measure: fresh samples ã ~ π(·|s), ã′ ~ π(·|s′) per minibatch, so at the start (σ = e^-0.5, 9
// actions, μ′ ≈ μ) it is about σ·√2·E[χ₉] ≈ 2.49, for every regulariser; it draws nothing from
// the training's random stream (the same records otherwise: SameSeedSameLogs...).
TEST(TrainCli, UpdateActionFluctuationIsTheReferencesSampledMeasure) {
  for (const char* kind : {"none", "sapps", "caps"}) {
    SCOPED_TRACE(kind);
    const std::string a = fresh_dir(std::string("fluct_") + kind);
    ASSERT_EQ(run_cli("train" + kTiny + " --set train.total_steps=240 --set regulariser.kind=" + kind + " --seed 5 --out " + a).code, 0);
    int seen = 0;
    for (const auto& r : records(a)) {
      if (!r.contains("loss_clip")) continue;
      ASSERT_TRUE(r.contains("update_action_fluctuation")) << r.dump();
      const double f = r["update_action_fluctuation"];
      EXPECT_GT(f, 2.2);
      EXPECT_LT(f, 3.2);
      ++seen;
    }
    EXPECT_EQ(seen, 3);
    std::ifstream csv(a + "/metrics.csv");
    std::string header;
    std::getline(csv, header);
    EXPECT_NE(header.find("update_action_fluctuation"), std::string::npos) << header;
  }
}

TEST(TrainCli, QuadcopterPpoLearnsToHover) {
  const std::string a = fresh_dir("quad_learn");
  const auto r = run_cli("train --config quadcopter/ppo --set train.total_steps=200000 --seed 0 --out " + a);
  ASSERT_EQ(r.code, 0) << r.out;
  const auto recs = records(a);
  ASSERT_EQ(recs.size(), 21u);
  EXPECT_LT(recs.front()["test_return"].get<double>(), -80.0);
  EXPECT_GT(r.last["test_return"].get<double>(), -30.0) << "PPO did not learn to hover in 200k steps";
}

}  // namespace
