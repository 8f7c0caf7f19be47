// The training presets of configs/ao: they load, they carry the reference code's values
// (docs/reference-code.md R§5.2, checked against its numbers, not the struct), overrides, round trip, docs.
#include <gtest/gtest.h>

#include "tests/support/temp_config.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "envs/ao/ao_config_io.hpp"
#include "exp/train_config.hpp"
#include "envs/mujoco/mujoco_config_io.hpp"
#include "exp/train_config_io.hpp"

#include "tests/support/generated_doc.hpp"

namespace sapps {
namespace {

const std::string kConfigDir = SAPPS_CONFIG_DIR;

std::string write_temp(const std::string& text) { return testing_util::write_temp_config(text); }

TrainConfig load(const std::string& name, const std::vector<std::string>& overrides = {}) {
  return load_train_config(name, overrides, kConfigDir);
}

TEST(TrainPresets, ListIsEveryCaseTimesEveryRegulariser) {
  std::vector<std::string> expected;
  for (const char* folder : {"quasi_static_dr0_2", "quasi_static_dr0_5", "v5", "v50", "v500"})
    for (const char* name : {"caps", "lipsnet_g", "lipsnet_l", "ppo", "sapps"})
      expected.push_back(std::string("ao/") + folder + "/" + name);
  for (const char* task : {"ant", "halfcheetah", "reacher", "swimmer", "walker2d"})
    for (const char* name : {"caps", "ppo", "sapps"}) expected.push_back(std::string("mujoco/") + task + "/" + name);
  for (const char* name : {"ddpg", "sac", "sac_sapps", "td3", "td3_sapps"})
    expected.push_back(std::string("offpolicy/halfcheetah/") + name);
  for (const char* name : {"caps", "ppo", "sapps"}) expected.push_back(std::string("quadcopter/") + name);
  for (const char* r : {"r1", "r2", "r3", "r4", "r5", "r6"}) expected.push_back(std::string("ao/rewards/") + r);  // Appendix E.2.3
  expected.push_back("toy/reach/ppo");  // the toy task (envs/toy/)
  expected.push_back("ao/imitation/oracle");  // the teacher–student of issue 15 and its fine-tuning experiment
  for (const char* name : {"caps", "lipsnet_g", "lipsnet_l", "ppo", "sapps"}) expected.push_back(std::string("ao/imitation/") + name);
  expected.push_back("ao/pass/student");  // a LEO pass (issue 15)
  for (const char* name : {"caps", "lipsnet_g", "lipsnet_l", "ppo", "sapps"}) expected.push_back(std::string("ao/pass/") + name);
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(train_config_presets(kConfigDir), expected);  // not the env presets configs/mujoco/<task>.toml
  // The top-level files are AO env presets, not training presets.
  const std::vector<std::string> presets = train_config_presets(kConfigDir);
  EXPECT_EQ(std::find(presets.begin(), presets.end(), "thesis"), presets.end());
}

TEST(TrainPresets, EveryPresetLoadsAndValidates) {
  const std::vector<std::string> presets = train_config_presets(kConfigDir);
  ASSERT_FALSE(presets.empty());
  for (const std::string& name : presets) {
    SCOPED_TRACE(name);
    TrainConfig c;
    ASSERT_NO_THROW(c = load(name));
    EXPECT_NO_THROW(validate_train_config(c));
    // The file name is its regulariser (offpolicy/: algorithm[_regulariser]); LipsNet runs add no
    // CAPS / SAPPS term (one kind per run).
    const std::string file = name.substr(name.rfind('/') + 1);
    if (name.rfind("offpolicy/", 0) == 0) {
      const auto bar = file.find('_');
      EXPECT_EQ(c.train.algorithm, file.substr(0, bar));
      EXPECT_EQ(c.regulariser.kind, bar == std::string::npos ? "none" : file.substr(bar + 1));
      continue;
    }
    if (c.train.algorithm == "imitation") {  // the teacher–student: TrainCli.ImitationClonesTheOracleIntoAPpoCheckpoint
      EXPECT_TRUE(name == "ao/imitation/oracle" || name == "ao/pass/student") << name;
      EXPECT_EQ(c.train.algorithm, "imitation");
      EXPECT_EQ(c.ao.dm.normalisation, "stroke");
      continue;
    }
    EXPECT_EQ(c.train.algorithm, "ppo");
    // ao/rewards/: Vanilla PPO, the file name its reward (RewardPresetsAreAppendixE2).
    EXPECT_EQ(c.regulariser.kind, file == "ppo" || name.rfind("ao/rewards/", 0) == 0 ? "none" : file);
    EXPECT_TRUE(c.lipsnet.apply_k_regulariser);  // the fix is on by default
    EXPECT_EQ(c.sapps.epsilon, "half_normal");
    if (name.rfind("ao/", 0) != 0) continue;  // the MuJoCo presets: MujocoPresetsAreTableB
    EXPECT_EQ(c.caps.noise_on, "observations");
    EXPECT_EQ(c.env.preset, "thesis");
    EXPECT_EQ(c.train.envs, 50);
    EXPECT_EQ(c.eval.episodes, 50);
    EXPECT_EQ(c.train.total_steps, 2'880'000);  // Table 6.2: 900 epochs × 3200 steps
  }
}

// configs/mujoco/<task>/{ppo,sapps,caps}: R§5.3 (the thesis's Tables B.1-B.6).
TEST(TrainPresets, MujocoPresetsAreTheReferencesTable) {
  struct Row {
    const char* task;
    int hidden, batch;
    double lr, caps_t, caps_s, caps_sigma, sapps_lambda, c_hm, eta;
  };
  const Row rows[] = {{"ant", 112, 64, 5e-5, 0.1, 0.5, 10, 0.5, 50, 1e-12},
                      {"halfcheetah", 96, 32, 5e-5, 1e-3, 0.5, 100, 0.1, 1000, 1e-6},
                      {"reacher", 80, 64, 3e-4, 0.1, 0.05, 1, 1e-3, 100, 1e-12},
                      {"swimmer", 80, 64, 5e-4, 1e-3, 5e-3, 100, 1e-4, 50, 1e-12},
                      {"walker2d", 96, 64, 1e-4, 1.0, 0.25, 25, 0.4, 25, 1e-9}};
  for (const Row& r : rows) {
    for (const char* m : {"ppo", "sapps", "caps"}) {
      SCOPED_TRACE(std::string(r.task) + "/" + m);
      const TrainConfig c = load(std::string("mujoco/") + r.task + "/" + m);
      EXPECT_EQ(c.env.kind, "mujoco");
      EXPECT_EQ(c.mujoco.task, r.task);
      EXPECT_EQ(c.network.kind, "mlp");
      EXPECT_EQ(c.network.activation, "tanh");
      EXPECT_EQ(c.network.max_action, 0.0);
      EXPECT_EQ(c.network.hidden, r.hidden);
      EXPECT_EQ(c.ppo.batch_size, r.batch);
      EXPECT_EQ(c.ppo.lr, r.lr);
      EXPECT_TRUE(c.ppo.lr_decay);
      EXPECT_FALSE(c.ppo.norm_adv);
      EXPECT_FALSE(c.ppo.value_clip);
      EXPECT_EQ(c.ppo.vf_coef, 0.25);
      EXPECT_EQ(c.ppo.gamma, 0.99);
      EXPECT_EQ(c.ppo.steps_per_collect, 2048);
      EXPECT_EQ(c.ppo.repeat_per_collect, 10);
      EXPECT_EQ(c.caps.lambda_t, r.caps_t);
      EXPECT_EQ(c.caps.lambda_s, r.caps_s);
      EXPECT_EQ(c.caps.sigma, r.caps_sigma);
      EXPECT_EQ(c.caps.noise_on, "state");
      EXPECT_EQ(c.sapps.lambda, r.sapps_lambda);
      EXPECT_EQ(c.sapps.c_hm, r.c_hm);
      EXPECT_EQ(c.sapps.eta, r.eta);
      EXPECT_EQ(c.sapps.distance, "full");
      EXPECT_EQ(c.train.envs, 8);
      EXPECT_EQ(c.eval.episodes, 10);
      EXPECT_EQ(c.train.total_steps, 300 * 30720);
      // The task's own v4 values come from its defaults.
      EXPECT_TRUE(mujoco_config_registry().differences(c.mujoco, mujoco_defaults(r.task)).empty());
    }
  }
  // The env's sections in the stored config are the [mujoco] ones, and it loads back the same.
  const TrainConfig c = load("mujoco/walker2d/sapps");
  const std::string toml = train_config_to_toml(c);
  EXPECT_NE(toml.find("[mujoco]"), std::string::npos);
  EXPECT_EQ(toml.find("[atmosphere]"), std::string::npos);
  EXPECT_THROW(load("mujoco/walker2d/sapps", {"network.kind=ao"}), ConfigError);
}

// configs/quadcopter/{ppo,sapps,caps}: Table 4.5 (R§5.4) as sapps's PPO can run it.
TEST(TrainPresets, QuadcopterPresetsAreTable45) {
  for (const char* m : {"ppo", "sapps", "caps"}) {
    SCOPED_TRACE(m);
    const TrainConfig c = load(std::string("quadcopter/") + m);
    EXPECT_EQ(c.env.kind, "quadcopter");
    EXPECT_EQ(c.quadcopter.action.bound, 0.2);
    EXPECT_EQ(c.quadcopter.sim.max_steps, 100);
    EXPECT_EQ(c.network.hidden, 64);
    EXPECT_EQ(c.network.activation, "relu");
    EXPECT_EQ(c.ppo.lr, 5e-4);
    EXPECT_EQ(c.ppo.gamma, 1.0);
    EXPECT_EQ(c.ppo.batch_size, 1000);
    EXPECT_EQ(c.ppo.steps_per_collect, 1000);
    EXPECT_EQ(c.train.envs, 10);
    EXPECT_EQ(c.ppo.repeat_per_collect, 10);
    EXPECT_EQ(c.sapps.lambda, 5e-3);
    EXPECT_EQ(c.sapps.c_hm, 1.0);
    EXPECT_EQ(c.caps.lambda_t, 5e-3);
    EXPECT_EQ(c.caps.lambda_s, 1e-4);
    EXPECT_EQ(c.caps.sigma, 0.01);
  }
  const std::string toml = train_config_to_toml(load("quadcopter/sapps"));
  EXPECT_NE(toml.find("[quadcopter]"), std::string::npos);
  EXPECT_EQ(toml.find("[atmosphere]"), std::string::npos);
}

// An experiment folder has one experiment.toml; its methods are that file with their regulariser.kind
// (ppo: none), so switching it by --set keeps the case's values, and the file itself is plain PPO.
TEST(TrainPresets, AnExperimentsMethodsAreItsFileWithTheirRegulariser) {
  for (const char* folder : {"v5", "v50", "v500", "quasi_static_dr0_2", "quasi_static_dr0_5"}) {
    const std::string base = std::string("ao/") + folder + "/";
    EXPECT_FALSE(std::filesystem::exists(kConfigDir + "/" + base + "ppo.toml")) << "one file per experiment";
    const std::string ppo = train_config_to_toml(load(base + "ppo"));
    EXPECT_EQ(load(base + "ppo").regulariser.kind, "none");
    EXPECT_EQ(train_config_to_toml(load_train_config(kConfigDir + "/" + base + "experiment.toml", {}, kConfigDir)), ppo);
    for (const char* name : {"sapps", "caps", "lipsnet_g", "lipsnet_l"}) {
      EXPECT_EQ(load(base + name).regulariser.kind, name) << base << name;
      EXPECT_EQ(train_config_to_toml(load(base + name, {"regulariser.kind=none"})), ppo) << base << name;
    }
  }
  // The name's method comes before the caller's overrides, and "experiment" is not a method.
  EXPECT_EQ(load("ao/v50/sapps", {"regulariser.kind=caps"}).regulariser.kind, "caps");
  EXPECT_THROW(load("ao/v50/experiment"), ConfigError);
  EXPECT_THROW(load("ao/v50/td3"), ConfigError);
}

TEST(TrainPresets, V50SappsHasTheSpecValues) {
  const TrainConfig c = load("ao/v50/sapps");
  EXPECT_EQ(c.regulariser.kind, "sapps");
  EXPECT_EQ(c.ao.atmosphere.mode, "dynamic");
  EXPECT_EQ(c.ao.atmosphere.velocity, 50.0);
  EXPECT_EQ(c.ao.atmosphere.r0, 0.10);
  EXPECT_EQ(c.ao.episode.steps, 20);
  EXPECT_EQ(c.ao.atmosphere.time_step, 1e-4);
  EXPECT_EQ(c.ao.sim.seed, 11);
  EXPECT_EQ(c.env.stack, 7);
  EXPECT_EQ(c.network.kind, "ao");
  EXPECT_EQ(c.network.hidden, 320);
  EXPECT_EQ(c.network.max_action, 10.0);
  EXPECT_EQ(c.network.log_std_init, -0.5);
  EXPECT_EQ(c.ppo.lr, 1e-6);
  EXPECT_FALSE(c.ppo.lr_decay);
  EXPECT_EQ(c.ppo.gamma, 0.95);
  EXPECT_EQ(c.ppo.gae_lambda, 0.95);
  EXPECT_EQ(c.ppo.clip, 0.05);
  EXPECT_TRUE(c.ppo.value_clip && c.ppo.norm_adv && c.ppo.recompute_adv && c.ppo.rew_norm);
  EXPECT_EQ(c.ppo.vf_coef, 0.25);
  EXPECT_EQ(c.ppo.ent_coef, 0.01);
  EXPECT_EQ(c.ppo.max_grad_norm, 0.5);
  EXPECT_EQ(c.ppo.steps_per_collect, 400);
  EXPECT_EQ(c.ppo.repeat_per_collect, 20);
  EXPECT_EQ(c.ppo.batch_size, 128);
  EXPECT_EQ(c.ppo.action_bound_method, "clip");
  EXPECT_EQ(c.sapps.lambda, 0.075);
  EXPECT_EQ(c.sapps.c_hm, 3.0);
  EXPECT_EQ(c.sapps.eta, 1e-12);
  EXPECT_EQ(c.caps.lambda_t, 0.5);
  EXPECT_EQ(c.caps.lambda_s, 0.05);
  EXPECT_EQ(c.caps.sigma, 100.0);
  EXPECT_EQ(c.lipsnet.k_init, 0.3);
  EXPECT_EQ(c.lipsnet.lambda, 1e-7);
  EXPECT_EQ(c.lipsnet.eps, 1e-4);
  EXPECT_EQ(c.lipsnet.lr_k, 1e-7);
  EXPECT_EQ(c.lipsnet.k_hidden, 192);
  EXPECT_EQ(c.train.total_steps, 2'880'000);  // Table 6.2: 900 epochs × 3200 steps
  EXPECT_EQ(c.train.steps_per_epoch, 3200);
  EXPECT_EQ(c.train.envs, 50);
  EXPECT_EQ(c.eval.episodes, 50);
  EXPECT_EQ(c.eval.every_epochs, 1);
  // The reference env otherwise (configs/thesis.toml), apart from the keys the file writes differently.
  const AoConfig thesis = load_ao_config("thesis", {}, kConfigDir);
  EXPECT_EQ(ao_config_differences(c.ao, thesis), (std::vector<std::string>{"sim.precision", "sim.seed"}));
}

TEST(TrainPresets, V5AndV500HaveTheirOwnValues) {
  const TrainConfig v5 = load("ao/v5/caps");
  EXPECT_EQ(v5.ao.atmosphere.velocity, 5.0);
  EXPECT_EQ(v5.env.stack, 9);
  EXPECT_EQ(v5.network.hidden, 480);
  EXPECT_EQ(v5.ppo.clip, 0.10);
  EXPECT_EQ(v5.ppo.batch_size, 256);
  EXPECT_EQ(v5.caps.lambda_t, 0.1);
  EXPECT_EQ(v5.sapps.lambda, 0.05);
  EXPECT_EQ(v5.sapps.c_hm, 7.0);
  EXPECT_EQ(v5.lipsnet.k_init, 3.0);
  EXPECT_EQ(v5.lipsnet.lambda, 1e-5);
  EXPECT_EQ(v5.lipsnet.k_hidden, 256);

  const TrainConfig v500 = load("ao/v500/lipsnet_g");
  EXPECT_EQ(v500.ao.atmosphere.velocity, 500.0);
  EXPECT_EQ(v500.ao.atmosphere.r0, 0.10);
  EXPECT_EQ(v500.env.stack, 7);
  EXPECT_EQ(v500.network.hidden, 320);
  EXPECT_EQ(v500.ppo.clip, 0.05);
  EXPECT_EQ(v500.ppo.batch_size, 128);
  EXPECT_EQ(v500.sapps.lambda, 0.05);
  EXPECT_EQ(v500.sapps.c_hm, 1.0);
  EXPECT_EQ(v500.caps.lambda_t, 0.5);
  EXPECT_EQ(v500.lipsnet.k_init, 3.0);
  EXPECT_EQ(v500.lipsnet.lambda, 1e-3);
  EXPECT_EQ(v500.lipsnet.k_hidden, 192);
}

// Quasi-static, key by key against the thesis's Table 6.4 (over Table 6.2's common values), at
// D/r0 = 2 (r0 = 0.25 m) and 5 (r0 = 0.10 m): one frozen screen per env, the test episodes on the
// training envs' screens (the reference's test_envs = train_envs); everything else is the 50 m/s run's.
TEST(TrainPresets, QuasiStaticIsTable64) {
  struct Case {
    const char* folder;
    double r0, d_over_r0, sapps_lambda, c_hm;
  };
  for (const Case& k : {Case{"quasi_static_dr0_5", 0.10, 5.0, 0.5, 1.0}, Case{"quasi_static_dr0_2", 0.25, 2.0, 1.0, 3.0}}) {
    SCOPED_TRACE(k.folder);
    const std::string folder = k.folder;
    TrainConfig qs = load("ao/" + folder + "/sapps");
    EXPECT_EQ(qs.ao.atmosphere.mode, "quasi_static");
    EXPECT_EQ(qs.ao.atmosphere.screens, "per_env");
    EXPECT_EQ(qs.ao.atmosphere.r0, k.r0);
    EXPECT_DOUBLE_EQ(qs.ao.sim.telescope_diameter / qs.ao.atmosphere.r0, k.d_over_r0);
    EXPECT_EQ(qs.ppo.lr, 5e-5);                       // lr
    EXPECT_EQ(qs.ppo.clip, 0.15);                     // clipping ε
    EXPECT_EQ(qs.ppo.batch_size, 256);                // batch size
    EXPECT_EQ(qs.network.hidden, 320);                // hidden layer size
    EXPECT_EQ(qs.env.stack, 5);                       // frame stacking No.
    EXPECT_TRUE(qs.ao.episode.flat_mirror_at_reset);  // flat scenario in episode config: yes
    EXPECT_EQ(qs.caps.lambda_t, 0.5);
    EXPECT_EQ(qs.caps.lambda_s, 0.05);
    EXPECT_EQ(qs.sapps.lambda, k.sapps_lambda);
    EXPECT_EQ(qs.sapps.c_hm, k.c_hm);
    EXPECT_EQ(qs.eval.seed_offset, 0u);               // tested on the training envs' own screens
    EXPECT_EQ(qs.train.total_steps, 2'880'000);       // Table 6.2
    // The rest is the 50 m/s case's (Table 6.2's common values, the reference env).
    qs.ao.atmosphere.mode = "dynamic";
    qs.ao.atmosphere.r0 = 0.10;
    qs.ppo.lr = 1e-6, qs.ppo.clip = 0.05, qs.ppo.batch_size = 128, qs.env.stack = 7;
    qs.ao.episode.flat_mirror_at_reset = false;
    qs.sapps.lambda = 0.075, qs.sapps.c_hm = 3.0;
    qs.eval.seed_offset = 1000000007;
    EXPECT_EQ(train_config_to_toml(qs), train_config_to_toml(load("ao/v50/sapps")));
  }
}

TEST(TrainPresets, MandatoryKeysExist) {
  const std::vector<std::string> keys = train_config_keys();
  for (const char* key : {"train.total_steps", "train.threads", "train.learner_threads", "train.envs", "eval.episodes", "env.preset", "env.stack",
                          "ppo.lr", "regulariser.kind", "sapps.epsilon", "caps.noise_on", "lipsnet.apply_k_regulariser"})
    EXPECT_NE(std::find(keys.begin(), keys.end(), key), keys.end()) << key;
  // One entry per member: env 3, plant 8, offpolicy 27, network 7, ppo 20, regulariser 1, sapps 5, caps 4, lipsnet 6,
  // imitation 11, train 7, eval 3.
  EXPECT_EQ(keys.size(), 102u);
  std::vector<std::string> sorted = keys;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(std::adjacent_find(sorted.begin(), sorted.end()), sorted.end()) << "duplicate key";
}

TEST(TrainPresets, EmptyNameIsTheDefaultsAndAPathIsAFile) {
  EXPECT_EQ(train_config_to_toml(load("")), train_config_to_toml(TrainConfig{}));
  const TrainConfig by_path = load_train_config(kConfigDir + "/ao/v5/experiment.toml", {}, kConfigDir);
  EXPECT_EQ(by_path.ao.atmosphere.velocity, 5.0);
  // A partial file keeps the defaults, and the AO env of its preset, for what it leaves out.
  const TrainConfig partial = load(write_temp("[env]\npreset = \"physical\"\n[ppo]\nlr = 3e-4\n[atmosphere]\nr0 = 0.2\n"));
  EXPECT_EQ(partial.ppo.lr, 3e-4);
  EXPECT_EQ(partial.ppo.clip, TrainConfig{}.ppo.clip);
  EXPECT_EQ(partial.ao.fiber.type, "single_mode");  // from physical.toml
  EXPECT_EQ(ao_config_differences(partial.ao, load_ao_config("physical", {}, kConfigDir)),
            std::vector<std::string>{"atmosphere.r0"});
}

// ---------------------------------------------------------------------------------------------------
// Overrides
// ---------------------------------------------------------------------------------------------------

TEST(TrainOverrides, EveryTypeOfTrainKey) {
  TrainConfig c;
  apply_train_override(c, "ppo.lr=3e-4");  // float
  EXPECT_EQ(c.ppo.lr, 3e-4);
  apply_train_override(c, "ppo.vf_coef=1");  // an integer for a float
  EXPECT_EQ(c.ppo.vf_coef, 1.0);
  apply_train_override(c, "network.log_std_init=-1.5");  // negative float
  EXPECT_EQ(c.network.log_std_init, -1.5);
  apply_train_override(c, "train.envs=8");  // int
  EXPECT_EQ(c.train.envs, 8);
  apply_train_override(c, "train.total_steps=123456789012");  // 64-bit int
  EXPECT_EQ(c.train.total_steps, 123456789012LL);
  apply_train_override(c, "eval.seed_offset=8000000000000000000");  // unsigned 64-bit
  EXPECT_EQ(c.eval.seed_offset, 8000000000000000000ULL);
  apply_train_override(c, "ppo.rew_norm=false");  // bool
  EXPECT_FALSE(c.ppo.rew_norm);
  apply_train_override(c, "regulariser.kind=caps");  // enum, bare
  EXPECT_EQ(c.regulariser.kind, "caps");
  apply_train_override(c, "regulariser.kind=\"lipsnet_l\"");  // enum, quoted
  EXPECT_EQ(c.regulariser.kind, "lipsnet_l");
  apply_train_override(c, "env.preset=configs/my env.toml");  // free string
  EXPECT_EQ(c.env.preset, "configs/my env.toml");
  apply_train_override(c, "  train.threads = 16  ");  // spaces
  EXPECT_EQ(c.train.threads, 16);
  apply_train_override(c, "lipsnet.apply_k_regulariser=false");  // the reference's dead λK²
  EXPECT_FALSE(c.lipsnet.apply_k_regulariser);
}

TEST(TrainOverrides, AoKeysGoToTheEnvConfig) {
  TrainConfig c;
  apply_train_override(c, "atmosphere.velocity=500");
  EXPECT_EQ(c.ao.atmosphere.velocity, 500.0);
  apply_train_override(c, "sim.precision=float64");
  EXPECT_EQ(c.ao.sim.precision, "float64");
  apply_train_override(c, "atmosphere.mode=quasi_static");
  EXPECT_EQ(c.ao.atmosphere.mode, "quasi_static");
}

TEST(TrainOverrides, AppliedInOrderAfterTheFile) {
  const TrainConfig c = load("ao/v50/sapps", {"ppo.lr=1e-5", "ppo.lr=2e-5", "atmosphere.velocity=5", "train.threads=8",
                                              "sim.precision=float64"});
  EXPECT_EQ(c.ppo.lr, 2e-5);
  EXPECT_EQ(c.ao.atmosphere.velocity, 5.0);
  EXPECT_EQ(c.train.threads, 8);
  EXPECT_EQ(c.ao.sim.precision, "float64");
  EXPECT_EQ(c.sapps.c_hm, 3.0);  // the file's value survives
  EXPECT_EQ(c.env.stack, 7);
}

// An env.preset override picks the AO preset the file's AO sections then apply to.
TEST(TrainOverrides, EnvPresetOverrideIsReadFirst) {
  const TrainConfig c = load("ao/v500/ppo", {"env.preset=physical"});
  EXPECT_EQ(c.env.preset, "physical");
  EXPECT_EQ(c.ao.fiber.type, "single_mode");           // physical.toml
  EXPECT_EQ(c.ao.atmosphere.velocity, 500.0);          // the file, on top of it
  EXPECT_EQ(c.ao.sim.precision, "float32");
  EXPECT_EQ(c.ao.observation.dtype, "float16");        // the file writes it; physical has float32
}

// ---------------------------------------------------------------------------------------------------
// Round trip and docs
// ---------------------------------------------------------------------------------------------------

void expect_round_trip(const TrainConfig& c) {
  const std::string text = train_config_to_toml(c);
  const TrainConfig back = load(write_temp(text));
  EXPECT_EQ(train_config_to_toml(back), text);
  EXPECT_TRUE(ao_config_differences(back.ao, c.ao).empty());
  for (const std::vector<std::string>& keys : {train_config_keys(), ao_config_keys()})
    for (const std::string& key : keys) {
      const std::string section = key.substr(0, key.find('.')), leaf = key.substr(key.find('.') + 1);
      const auto at = text.find("\n[" + section + "]\n");
      ASSERT_NE(at, std::string::npos) << section;
      EXPECT_NE(text.find("\n" + leaf + " = ", at), std::string::npos) << key;
    }
}

TEST(TrainRoundTrip, PresetsAndAwkwardValues) {
  expect_round_trip(load("ao/v50/sapps"));
  expect_round_trip(load("ao/quasi_static_dr0_2/lipsnet_l"));
  TrainConfig odd = load("ao/v5/caps", {"env.preset=physical"});
  odd.ppo.lr = 0.1 + 0.2;  // 0.30000000000000004: needs all 17 digits
  odd.sapps.eta = 1.0 / 3.0 * 1e-12;
  odd.train.total_steps = 900'719'925'474;
  odd.eval.seed_offset = 8'999'999'999'999'999'999ULL;
  odd.caps.sigma = 1e6;
  odd.ao.atmosphere.r0 = 0.1 + 0.7;
  validate_train_config(odd);
  expect_round_trip(odd);
  const TrainConfig back = load(write_temp(train_config_to_toml(odd)));
  EXPECT_EQ(back.ppo.lr, odd.ppo.lr);
  EXPECT_EQ(back.eval.seed_offset, odd.eval.seed_offset);
  EXPECT_EQ(back.ao.fiber.type, "single_mode");
}

TEST(TrainDocs, DocsFileIsTheGeneratedReference) {
  test::expect_generated_doc("docs/train-config.md", train_config_reference_markdown(), "SAPPS_REGENERATE_DOCS=1 <build>/tests/test_exp --gtest_filter=TrainDocs.*");
}

TEST(TrainDocs, ReferenceHasEveryKeyWithTypeDefaultAndRange) {
  const std::string md = train_config_reference_markdown();
  for (const std::string& key : train_config_keys()) EXPECT_NE(md.find("| `" + key + "` |"), std::string::npos) << key;
  EXPECT_NE(md.find("| `ppo.lr` | float | `1e-6` | in (0, 1] |"), std::string::npos);
  EXPECT_NE(md.find("| `ppo.clip` | float | `0.05` | in (0, 1) |"), std::string::npos);
  EXPECT_NE(md.find("| `train.envs` | int | `50` | in [1, 4096] |"), std::string::npos);
  EXPECT_NE(md.find("| `train.threads` | int | `1` | in [1, 256] |"), std::string::npos);
  EXPECT_NE(md.find("| `eval.episodes` | int | `50` | in [1, 100000] |"), std::string::npos);
  EXPECT_NE(md.find("| `regulariser.kind` | enum | `none` | `none` \\| `sapps` \\| `caps` \\| `lipsnet_g` \\| `lipsnet_l` |"),
            std::string::npos);
  EXPECT_NE(md.find("| `env.preset` | string | `\"thesis\"` | any string |"), std::string::npos);
}

}  // namespace
// Appendix E.2.3's reward study: r1..r6 (Eq. E.2a-f) as weights of the env's reward terms, each
// preset the D/r0 = 5 Vanilla PPO run (Table 6.4) with only [reward] changed; r4 is every preset's.
TEST(TrainPresets, RewardPresetsAreAppendixE2) {
  struct Case {
    const char* name;
    double coupling, ssim, tilt;
  };
  const TrainConfig ppo = load("ao/quasi_static_dr0_5/ppo");
  for (const Case& k : {Case{"r1", 0, 0, 1}, Case{"r2", 0, 1, 0}, Case{"r3", 1, 0, 0}, Case{"r4", 1, 0, 0.05},
                        Case{"r5", 1, 1, 0}, Case{"r6", 1, 1, 0.05}}) {
    SCOPED_TRACE(k.name);
    TrainConfig r = load(std::string("ao/rewards/") + k.name);
    EXPECT_EQ(r.ao.reward.coupling_weight, k.coupling);
    EXPECT_EQ(r.ao.reward.ssim_weight, k.ssim);
    EXPECT_EQ(r.ao.reward.tilt_weight, k.tilt);
    EXPECT_EQ(r.ao.reward.strehl_weight, 0.0);
    r.ao.reward = ppo.ao.reward;
    EXPECT_EQ(train_config_to_toml(r), train_config_to_toml(ppo));
  }
  EXPECT_EQ(ppo.ao.reward.coupling_weight, 1.0);
  EXPECT_EQ(ppo.ao.reward.tilt_weight, 0.05);
}

}  // namespace sapps
