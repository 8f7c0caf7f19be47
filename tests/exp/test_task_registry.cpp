// The task registry (exp/tasks/tasks.def): every task has its configuration part and its envs part,
// env.kind's choices are the list, and the toy task — added through the registry alone — is a
// task like the others: its training file, its [toy] section, its env presets and its model.
#include <gtest/gtest.h>

#include <fstream>
#include <set>

#include "core/error.hpp"
#include "envs/toy/toy_config.hpp"
#include "exp/env_presets.hpp"
#include "exp/task_registry.hpp"
#include "exp/train_config_io.hpp"
#include "exp/train_envs.hpp"

namespace sapps {
namespace {

const std::string kConfigDir = SAPPS_CONFIG_DIR;

std::vector<double> rollout(Env& env, uint64_t seed, int steps) {
  std::vector<double> obs, all;
  Info info;
  env.reset(seed, obs, info);
  all = obs;
  std::vector<double> a(size_t(env.action_space().size()), 0.5);
  Transition t;
  for (int k = 0; k < steps; ++k) {
    env.step(a, t);
    all.insert(all.end(), t.obs.begin(), t.obs.end());
    all.push_back(t.reward);
  }
  return all;
}

TEST(TaskRegistry, EveryTaskHasBothPartsInOneOrder) {
  const auto& configs = task_configs();
  const auto& specs = task_specs();
  ASSERT_EQ(configs.size(), specs.size());
  std::string choices;
  for (size_t i = 0; i < specs.size(); ++i) {
    EXPECT_EQ(configs[i]->kind(), specs[i]->kind()) << i;
    EXPECT_EQ(&task_config(specs[i]->kind()), configs[i]);
    EXPECT_EQ(&task_spec(specs[i]->kind()), specs[i]);
    choices += (i ? "|" : "") + specs[i]->kind();
  }
  EXPECT_EQ(task_kind_choices(), choices);
  EXPECT_EQ(specs.front()->kind(), "ao");  // the default env.kind
  EXPECT_THROW(task_spec("nosuchtask"), ConfigError);
  // env.kind takes exactly the registry's kinds.
  for (const TaskSpec* t : specs) {
    try {
      load_train_config("", {"env.kind=" + t->kind()}, kConfigDir);
    } catch (const ConfigError& e) {
      EXPECT_EQ(std::string(e.what()).find("one of"), std::string::npos) << t->kind() << ": " << e.what();
    }
  }
  try {
    load_train_config("", {"env.kind=nosuchtask"}, kConfigDir);
    ADD_FAILURE() << "an unknown env.kind was accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "env.kind");
  }
}

TEST(TaskRegistry, EnvPresetNamesFindTheirTask) {
  EXPECT_EQ(env_preset_task("thesis").kind(), "ao");
  EXPECT_EQ(env_preset_task("some/file.toml").kind(), "ao");
  EXPECT_EQ(env_preset_task("mujoco/hopper").kind(), "mujoco");
  EXPECT_EQ(env_preset_task("quadcopter/hover").kind(), "quadcopter");
  EXPECT_EQ(env_preset_task("toy/reach").kind(), "toy");
  EXPECT_THROW(env_preset_task("plant/anything"), ConfigError);  // a plant is configured in a training file
  std::set<std::string> ids;
  for (const GymId& g : gym_ids()) {
    EXPECT_TRUE(ids.insert(g.id).second) << "duplicate id " << g.id;
    EXPECT_GT(g.seconds_per_step, 0) << g.id;
  }
  EXPECT_TRUE(ids.count("ToyReach-v0"));
  EXPECT_TRUE(ids.count("WslAo-v0"));
}

TEST(TaskRegistry, TheToyTaskIsConfiguredThroughItsOwnSection) {
  const TrainConfig c = load_train_config("toy/reach/ppo", {"toy.dims=3", "toy.damping=0.5"}, kConfigDir);
  EXPECT_EQ(c.env.kind, "toy");
  EXPECT_EQ(c.tasks.get<ToyConfig>().dims, 3);
  EXPECT_EQ(c.tasks.get<ToyConfig>().damping, 0.5);
  EXPECT_EQ(c.tasks.get<ToyConfig>().max_steps, 50);  // the preset's
  // Its section is written out and read back to the same configuration.
  const std::string toml = train_config_to_toml(c);
  EXPECT_NE(toml.find("[toy]"), std::string::npos);
  EXPECT_NE(toml.find("dims = 3"), std::string::npos);
  const std::string file = testing::TempDir() + "/sapps_toy_roundtrip.toml";
  {
    std::ofstream out(file);
    out << toml;
  }
  EXPECT_EQ(train_config_to_toml(load_train_config(file, {}, kConfigDir)), toml);
  // Its keys are range-checked and named.
  try {
    load_train_config("toy/reach/ppo", {"toy.dims=0"}, kConfigDir);
    ADD_FAILURE() << "toy.dims = 0 was accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "toy.dims");
  }
  // The [toy] section is the toy task's: another task's run does not write it.
  EXPECT_EQ(train_config_to_toml(load_train_config("quadcopter/ppo", {}, kConfigDir)).find("[toy]"), std::string::npos);
}

TEST(TaskRegistry, TheToyModelMakesEnvsAsItsPresetsDo) {
  const TrainConfig c = load_train_config("toy/reach/ppo", {}, kConfigDir);
  const TrainEnvs made(c);
  const auto envs = made.make_many(3, 7);
  ASSERT_EQ(envs.size(), 3u);
  EXPECT_EQ(envs[0]->observation_space().size(), 4);
  EXPECT_EQ(envs[0]->action_space().size(), 2);
  EXPECT_EQ(made.ao_system(), nullptr);
  EXPECT_FALSE(made.is_single_env());
  // Env i of the run equals env i of the env preset with the same keys and seed.
  PresetEnvs preset = make_preset_envs("toy/reach", {"toy.seed=7"}, kConfigDir, 3);
  EXPECT_EQ(preset.kind, "toy");
  for (size_t i = 0; i < 3; ++i) EXPECT_EQ(rollout(*envs[i], 11, 60), rollout(*preset.envs[i], 11, 60)) << i;
  EXPECT_NE(rollout(*envs[0], 11, 5), rollout(*envs[1], 11, 5));  // their own random streams
  // 50 steps and the episode is truncated; it never terminates.
  std::vector<double> obs;
  Info info;
  envs[0]->reset(3, obs, info);
  Transition t;
  for (int k = 1; k <= 50; ++k) {
    envs[0]->step({0.1, -0.1}, t);
    EXPECT_FALSE(t.terminated);
    EXPECT_EQ(t.truncated, k == 50) << k;
    EXPECT_NEAR(t.reward, -t.info.get("distance") - 0.01 * 0.02, 1e-12);
  }
  EXPECT_THROW(envs[0]->step({0.0}, t), InputError);  // the wrong size
  EXPECT_THROW(make_preset_env("toy/reach", {}, kConfigDir, 0, 3), ConfigError);  // no frame stack
}

}  // namespace
}  // namespace sapps
