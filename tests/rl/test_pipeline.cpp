// Training on an external plant (env.kind = plant, over tools/plant_bridge.py's simulated back end),
// starting a run from another run's checkpoint (--init-from), and `sapps pipeline` (sim → real → sim).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "tests/support/cli_run.hpp"
#include "tests/support/run_dirs.hpp"

namespace {

using sapps::test::run_cli;
namespace fs = std::filesystem;

std::string fresh_dir(const std::string& name) { return sapps::test::fresh_dir("pipeline_" + name); }
std::vector<nlohmann::json> records(const std::string& dir) { return sapps::test::read_records(dir, false); }

int count_lines(const std::string& file, const std::string& what) {
  std::ifstream in(file);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) n += line == what;
  return n;
}

// A plant run: one env, a collect of 10 flights of 100 steps, two test flights per evaluation.
std::string plant_run(const std::string& bridge_args) {
  return " --config quadcopter/ppo --set env.kind=plant --set train.envs=1 --set ppo.steps_per_collect=1000"
         " --set train.steps_per_epoch=1000 --set train.total_steps=2000 --set eval.episodes=2"
         " \"--set=plant.command=/usr/bin/python3 {tools}/plant_bridge.py --backend sim " + bridge_args + "\"";
}

TEST(PlantTraining, TrainsAndFliesTheTestEpisodesInTurn) {
  const std::string dir = fresh_dir("plant"), log = dir + ".log";
  fs::remove(log);
  const auto r = run_cli("train --seed 4 --out " + dir + plant_run("--log " + log));
  ASSERT_EQ(r.code, 0) << r.out;
  const auto recs = records(dir);
  ASSERT_EQ(recs.size(), 3u);  // epochs 0, 1, 2
  for (const auto& j : recs) EXPECT_TRUE(j["test_return"].is_number());
  EXPECT_TRUE(recs[1]["train_return"].is_number());
  // 2000 training steps and 3 evaluations × 2 test flights × 100 steps, all on the one plant.
  EXPECT_EQ(count_lines(log, "step"), 2000 + 3 * 2 * 100);
  EXPECT_EQ(count_lines(log, "hello"), 1);
  EXPECT_EQ(count_lines(log, "close"), 1);
  EXPECT_EQ(count_lines(log, "stop"), 0);
  // A plant run cannot be replayed, so it cannot be resumed.
  const auto again = run_cli("train --seed 4 --resume --out " + dir + plant_run(""));
  EXPECT_EQ(again.code, 2) << again.out;
  EXPECT_NE(again.out.find("cannot be resumed"), std::string::npos) << again.out;
}

TEST(PlantTraining, APlantThatSendsGarbageIsStoppedAndTheRunEndsWithAnError) {
  const std::string dir = fresh_dir("garbage"), log = dir + ".log";
  fs::remove(log);
  const auto r = run_cli("train --seed 4 --out " + dir + plant_run("--garbage-after 450 --log " + log));
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("error: plant:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("safe stop sent and acknowledged"), std::string::npos) << r.out;
  EXPECT_EQ(count_lines(log, "stop"), 1);
  EXPECT_EQ(records(dir).size(), 1u);  // the epoch-0 record stays
  EXPECT_TRUE(fs::is_regular_file(dir + "/config.toml"));
}

TEST(InitFrom, ANewRunStartsFromTheCheckpointsPolicy) {
  const std::string a = fresh_dir("init_a"), b = fresh_dir("init_b");
  const std::string quick = " --config quadcopter/ppo --set train.total_steps=20000 --seed 1";
  const auto ra = run_cli("train" + quick + " --out " + a);
  ASSERT_EQ(ra.code, 0) << ra.out;
  const auto rb = run_cli("train" + quick + " --out " + b + " --init-from " + a + "/checkpoint.pt");
  ASSERT_EQ(rb.code, 0) << rb.out;
  // Same test envs (same seed and config): B's epoch-0 test is A's trained policy, not a fresh one.
  const auto ea = records(a), eb = records(b);
  EXPECT_DOUBLE_EQ(eb.front()["test_return"].get<double>(), ea.back()["test_return"].get<double>());
  EXPECT_NE(eb.front()["test_return"].get<double>(), ea.front()["test_return"].get<double>());

  // A checkpoint of other sizes is refused before training, naming both.
  const auto bad = run_cli("train --config mujoco/halfcheetah/ppo --out " + fresh_dir("init_c") + " --init-from " + a +
                           "/checkpoint.pt");
  EXPECT_EQ(bad.code, 2) << bad.out;
  EXPECT_NE(bad.out.find("reads 2 state values and acts on 1; this env has 17 and 6"), std::string::npos) << bad.out;
  const auto missing = run_cli("train" + quick + " --out " + fresh_dir("init_d") + " --init-from /nonexistent.pt");
  EXPECT_EQ(missing.code, 2) << missing.out;
}

TEST(Pipeline, ThreeStagesEachFromThePreviousOne) {
  const std::string out = fresh_dir("qc");
  const std::string args = "pipeline quadcopter --seed 3 --out " + out +
                           " --set train.total_steps=2000 --set train.steps_per_epoch=1000 --set eval.episodes=2";
  const auto r = run_cli(args);
  ASSERT_EQ(r.code, 0) << r.out;
  const auto& stages = r.last["stages"];
  ASSERT_EQ(stages.size(), 3u);
  const char* kinds[] = {"quadcopter", "plant", "quadcopter"};
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(stages[k]["env_kind"], kinds[k]);
    EXPECT_EQ(stages[k]["seed"], 3 + k);
    EXPECT_EQ(stages[k]["steps"], 2000);
    EXPECT_EQ(stages[k]["first_global_step"], 2000 * k);
    EXPECT_TRUE(stages[k]["test_return"].is_number());
    if (k > 0) EXPECT_EQ(stages[k]["init_from"], stages[k - 1]["dir"].get<std::string>() + "/checkpoint.pt");
  }
  EXPECT_TRUE(stages[0]["init_from"].is_null());
  // One axis of env steps over the stages: 3 records (epochs 0-2) per stage.
  std::ifstream csv(out + "/pipeline_metrics.csv");
  std::string line;
  std::vector<std::string> rows;
  while (std::getline(csv, line)) rows.push_back(line);
  ASSERT_EQ(rows.size(), 1u + 9u);
  EXPECT_EQ(rows[4].substr(0, 23), "2,real,plant,2000,0,0,,");
  EXPECT_EQ(rows[9].substr(0, 34), "3,sim_again,quadcopter,6000,2000,2");

  // Run again: every stage is done and skipped; the summary is the same.
  const auto again = run_cli(args);
  ASSERT_EQ(again.code, 0) << again.out;
  EXPECT_NE(again.out.find("stage 3 (sim_again) is done, skipped"), std::string::npos) << again.out;
  EXPECT_EQ(again.last, r.last);
}

TEST(Pipeline, BadFilesAndKeysAreRefusedBeforeAnyStageRuns) {
  const std::string dir = fresh_dir("bad");
  fs::create_directories(dir);
  auto write = [&](const std::string& text) {
    std::ofstream(dir + "/p.toml") << text;
    return dir + "/p.toml";
  };
  const std::string head = "[pipeline]\nbase = \"quadcopter/ppo\"\n";
  const auto unknown = run_cli("pipeline " + write(head + "[[stage]]\nname = \"a\"\nsett = []\n") + " --out " + dir + "/o");
  EXPECT_EQ(unknown.code, 2);
  EXPECT_EQ(unknown.last["key"], "stage[1].sett") << unknown.out;
  const auto twice = run_cli("pipeline " + write(head + "[[stage]]\nname = \"a\"\n[[stage]]\nname = \"a\"\n") + " --out " + dir + "/o");
  EXPECT_EQ(twice.code, 2);
  EXPECT_EQ(twice.last["key"], "stage[2].name") << twice.out;
  // A bad key in the last stage stops the pipeline before the first stage trains.
  const auto late = run_cli("pipeline " +
                            write(head + "[[stage]]\nname = \"a\"\n[[stage]]\nname = \"b\"\nset = [\"ppo.lr=7\"]\n") +
                            " --out " + dir + "/o");
  EXPECT_EQ(late.code, 2);
  EXPECT_EQ(late.last["key"], "ppo.lr") << late.out;
  EXPECT_NE(late.out.find("(pipeline stage b)"), std::string::npos) << late.out;
  EXPECT_FALSE(fs::exists(dir + "/o/1_a"));
  const auto none = run_cli("pipeline nosuchpipeline --out " + dir + "/o");
  EXPECT_EQ(none.code, 2);
  EXPECT_NE(none.out.find("available: quadcopter, quadcopter_crazyflie"), std::string::npos) << none.out;
}

}  // namespace
