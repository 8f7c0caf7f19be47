// Every training preset of configs/ against the thesis's hyperparameter tables (shared/thesis/
// thesis.txt): Table 6.2 (common AO values) with Table 6.6 (5 / 50 / 500 m/s) or 6.4 (quasi-static),
// B.1 (common MuJoCo values) with B.2-B.6 (one per task), and 4.5 (quadcopter). Each value below is
// the table's, as it prints it; a preset is read by key from its resolved configuration (what
// `sapps config` shows). Where a preset deliberately holds another value, the row says so and why,
// and checks the preset's value. Rows that name no configuration value (the optimiser, the seed
// count, Tianshou's replay-buffer size of an on-policy run) are listed with the reason.
#include <gtest/gtest.h>

#include <toml++/toml.h>

#include <map>
#include <sstream>
#include <set>
#include <string>
#include <variant>
#include <vector>

#include "exp/train_config_io.hpp"

namespace sapps {
namespace {

const std::string kConfigDir = SAPPS_CONFIG_DIR;

using Value = std::variant<double, bool, std::string>;

struct Row {
  const char* table;
  const char* hyperparameter;  // the table's row name
  const char* key;             // the configuration key, "" where none
  Value value;                 // what the preset must hold
  const char* note = "";       // why it is not the table's printed value, or why there is no key
};

// Which table rows apply to which preset folders.
struct Family {
  std::vector<std::string> presets;  // preset names, e.g. "ao/v50/sapps"
  std::vector<Row> rows;
};

std::vector<std::string> ao_presets(const std::string& folder) {
  std::vector<std::string> out;
  for (const char* m : {"ppo", "sapps", "caps", "lipsnet_g", "lipsnet_l"}) out.push_back("ao/" + folder + "/" + m);
  return out;
}

std::vector<std::string> three_methods(const std::string& folder) {
  std::vector<std::string> out;
  for (const char* m : {"ppo", "sapps", "caps"}) out.push_back(folder + "/" + m);
  return out;
}

const std::vector<Row> kTable62 = {
    {"6.2", "Optimizer: Adam", "", {}, "sapps's PPO has only Adam"},
    {"6.2", "Activation function: ReLU", "network.kind", std::string("ao"), "the AO heads and combiner are ReLU (R§4.2)"},
    {"6.2", "Max gradient norm: 0.5", "ppo.max_grad_norm", 0.5},
    {"6.2", "Number of epochs: 900 (× steps per epoch)", "train.total_steps", 2'880'000.0},
    {"6.2", "Steps per epoch: 3200", "train.steps_per_epoch", 3200.0},
    {"6.2", "Steps per iteration: 400", "ppo.steps_per_collect", 400.0},
    {"6.2", "Network updates per iteration: 20", "ppo.repeat_per_collect", 20.0},
    {"6.2", "Discount factor γ: 0.95", "ppo.gamma", 0.95},
    {"6.2", "GAE lambda λ: 0.95", "ppo.gae_lambda", 0.95},
    {"6.2", "Value function loss coefficient: 0.25", "ppo.vf_coef", 0.25},
    {"6.2", "Entropy coefficient: 0.01", "ppo.ent_coef", 0.01},
    {"6.2", "Advantage normalization: True", "ppo.norm_adv", true},
    {"6.2", "Reward normalization: True", "ppo.rew_norm", true},
    {"6.2", "parallel training environments: 50", "train.envs", 50.0},
    {"6.2", "Parallel testing environments: 50", "eval.episodes", 50.0, "one test episode per test env"},
    {"6.2", "Frame stacking: States and actions", "network.kind", std::string("ao"),
     "the ao network reads stacked observation and action frames (its stack: Tables 6.4/6.6)"},
    {"6.2", "Random seeds per configuration: 10", "", {}, "a campaign's seed count, not a run's setting"},
};

// Table 6.6, one column: velocity, then the rows in the table's order.
std::vector<Row> table66(double v, double clip, double batch, double hidden, double stack, double k_init, double lips_lambda,
                         double k_hidden, double caps_t, double sapps_lambda, double c_hm) {
  return {
      {"6.6", "v (column)", "atmosphere.velocity", v},
      {"6.6", "", "atmosphere.mode", std::string("dynamic")},
      {"6.6", "PPO lr: 1e-6", "ppo.lr", 1e-6},
      {"6.6", "PPO Clipping ε", "ppo.clip", clip},
      {"6.6", "PPO Buffer size", "", {}, "Tianshou's buffer of an on-policy run: only a capacity ≥ steps per iteration"},
      {"6.6", "PPO Batch size", "ppo.batch_size", batch},
      {"6.6", "PPO Hidden layer size", "network.hidden", hidden},
      {"6.6", "PPO Frame stacking No.", "env.stack", stack},
      {"6.6", "PPO Flat scenario in episode config.: No", "episode.flat_mirror_at_reset", false},
      {"6.6", "LipsNet Initial Lipschitz constant K_init", "lipsnet.k_init", k_init},
      {"6.6", "LipsNet Small constant ε: 1e-4", "lipsnet.eps", 1e-4},
      {"6.6", "LipsNet Regularization coefficient λ", "lipsnet.lambda", lips_lambda},
      {"6.6", "LipsNet Activation function in K(x): Tanh", "", {}, "the K-net is always Tanh (R§3.2)"},
      {"6.6", "LipsNet Hidden layers in K(x): [k, k/2]", "lipsnet.k_hidden", k_hidden},
      {"6.6", "LipsNet Learning rate in K(x): 1e-7", "lipsnet.lr_k", 1e-7},
      {"6.6", "CAPS Regularization coefficient λ_T", "caps.lambda_t", caps_t},
      {"6.6", "CAPS Regularization coefficient λ_S: 0.05", "caps.lambda_s", 0.05},
      {"6.6", "SAPPS Regularization coefficient λ_T", "sapps.lambda", sapps_lambda},
      {"6.6", "SAPPS Homogeneous ratio c_hm", "sapps.c_hm", c_hm},
  };
}

// Table 6.4, one column (D/r0 with D = 0.5 m).
std::vector<Row> table64(double r0, double sapps_lambda, double c_hm) {
  return {
      {"6.4", "D/r0 (column)", "atmosphere.r0", r0},
      {"6.4", "D (Table 6.1)", "sim.telescope_diameter", 0.5},
      {"6.4", "", "atmosphere.mode", std::string("quasi_static")},
      {"6.4", "the same static screen across all episodes (§6.2)", "atmosphere.screens", std::string("per_env"),
       "one frozen screen per env, kept for every episode; `shared` gives one for all envs"},
      {"6.4", "PPO lr: 5e-5", "ppo.lr", 5e-5},
      {"6.4", "PPO Clipping ε: 0.15", "ppo.clip", 0.15},
      {"6.4", "PPO Buffer size: 25,000", "", {}, "Tianshou's buffer of an on-policy run: only a capacity ≥ steps per iteration"},
      {"6.4", "PPO Batch size: 256", "ppo.batch_size", 256.0},
      {"6.4", "PPO Hidden layer size: 320", "network.hidden", 320.0},
      {"6.4", "PPO Frame stacking No.: 5", "env.stack", 5.0},
      {"6.4", "PPO Flat scenario in episode config.: Yes", "episode.flat_mirror_at_reset", true},
      {"6.4", "CAPS Regularization coefficient λ_T: 0.5", "caps.lambda_t", 0.5},
      {"6.4", "CAPS Regularization coefficient λ_S: 0.05", "caps.lambda_s", 0.05},
      {"6.4", "SAPPS Regularization coefficient λ_T", "sapps.lambda", sapps_lambda},
      {"6.4", "SAPPS Homogeneous ratio c_hm", "sapps.c_hm", c_hm},
  };
}

const std::vector<Row> kTableB1 = {
    {"B.1", "Optimizer: Adam", "", {}, "sapps's PPO has only Adam"},
    {"B.1", "Activation function: Tanh", "network.activation", std::string("tanh")},
    {"B.1", "", "network.kind", std::string("mlp")},
    {"B.1", "Clip range ε: 0.2", "ppo.clip", 0.2},
    {"B.1", "Max gradient norm: 0.5", "ppo.max_grad_norm", 0.5},
    {"B.1", "Number of epochs: 300 (× steps per epoch)", "train.total_steps", 300.0 * 30720,
     "300 epochs of 30,720 steps, see the next row"},
    {"B.1", "Steps per epoch: 30,000", "train.steps_per_epoch", 30720.0,
     "the reference's trainer collects whole 2,048-step iterations: 15 × 2,048 = 30,720 per epoch"},
    {"B.1", "Steps per iteration: 2,048", "ppo.steps_per_collect", 2048.0},
    {"B.1", "Network updates per iteration: 10", "ppo.repeat_per_collect", 10.0},
    {"B.1", "Discount factor γ: 0.99", "ppo.gamma", 0.99},
    {"B.1", "GAE lambda λ: 0.95", "ppo.gae_lambda", 0.95},
    {"B.1", "Value function loss coefficient: 0.25", "ppo.vf_coef", 0.25},
    {"B.1", "Replay buffer capacity: 4,096", "", {}, "Tianshou's buffer of an on-policy run: only a capacity ≥ steps per iteration"},
    {"B.1", "Advantage normalization: False", "ppo.norm_adv", false},
    {"B.1", "Reward normalization: True", "ppo.rew_norm", true},
    {"B.1", "Training / Testing environments: 8 / 10 (training)", "train.envs", 8.0},
    {"B.1", "Training / Testing environments: 8 / 10 (testing)", "eval.episodes", 10.0},
};

// Tables B.2-B.6: one task each.
std::vector<Row> table_b(const char* table, const char* task, double lr, double batch, double hidden, double caps_t,
                         double caps_s, double sapps_lambda, double c_hm) {
  return {
      {table, "task", "mujoco.task", std::string(task)},
      {table, "PPO Learning rate lr", "ppo.lr", lr},
      {table, "PPO Batch size", "ppo.batch_size", batch},
      {table, "PPO Actor/Critic hidden layer size [H, H]", "network.hidden", hidden},
      {table, "CAPS Regularization coefficient λ_T", "caps.lambda_t", caps_t},
      {table, "CAPS Regularization coefficient λ_S", "caps.lambda_s", caps_s},
      {table, "SAPPS Regularization coefficient λ_T", "sapps.lambda", sapps_lambda},
      {table, "SAPPS Homogeneous ratio c_hm", "sapps.c_hm", c_hm},
  };
}

const std::vector<Row> kTable45 = {
    {"4.5", "PPO Optimizer: Adam", "", {}, "sapps's PPO has only Adam"},
    {"4.5", "PPO Activation function: ReLU", "network.activation", std::string("relu")},
    {"4.5", "PPO Policy learning rate: 5e-4", "ppo.lr", 5e-4},
    {"4.5", "PPO Value learning rate: 1e-3", "ppo.value_lr", 1e-3},
    {"4.5", "PPO Policy / Value hidden layer: [64, 64]", "network.hidden", 64.0},
    {"4.5", "PPO Clipping ε: 0.20", "ppo.clip", 0.2},
    {"4.5", "PPO Discount factor γ: 1.0", "ppo.gamma", 1.0},
    {"4.5", "PPO Value function loss coefficient: 0.1", "ppo.vf_coef", 1.0,
     "the reference's value_ratio 0.1 has no effect: its value net learns plain MSE with its own Adam (R§5.4)"},
    {"4.5", "PPO Entropy coefficient: 0", "ppo.ent_coef", 0.0},
    {"4.5", "PPO Steps per episode: 100", "quadcopter.max_steps", 100.0},
    {"4.5", "PPO Random seeds per configuration: 10", "", {}, "a campaign's seed count, not a run's setting"},
    {"4.5", "CAPS Regularization coefficient λ_T (its value is lost in the thesis's text)", "caps.lambda_t", 5e-3,
     "the reference's value (R§5.4)"},
    {"4.5", "CAPS Regularization coefficient λ_S: 1e-4", "caps.lambda_s", 1e-4},
    {"4.5", "SAPPS Regularization coefficient λ_T: 5e-3", "sapps.lambda", 5e-3},
    {"4.5", "SAPPS Homogeneous ratio c_hm: 1.0", "sapps.c_hm", 1.0},
};

std::vector<Row> join(std::vector<Row> a, const std::vector<Row>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

std::vector<Family> families() {
  std::vector<Family> f;
  f.push_back({ao_presets("v5"), join(kTable62, table66(5, 0.10, 256, 480, 9, 3.0, 1e-5, 256, 0.10, 0.05, 7.0))});
  f.push_back({ao_presets("v50"), join(kTable62, table66(50, 0.05, 128, 320, 7, 0.3, 1e-7, 192, 0.50, 0.075, 3.0))});
  f.push_back({ao_presets("v500"), join(kTable62, table66(500, 0.05, 128, 320, 7, 3.0, 1e-3, 192, 0.50, 0.05, 1.0))});
  f.push_back({ao_presets("quasi_static_dr0_5"), join(kTable62, table64(0.10, 0.5, 1.0))});
  f.push_back({ao_presets("quasi_static_dr0_2"), join(kTable62, table64(0.25, 1.0, 3.0))});
  f.push_back({three_methods("mujoco/walker2d"), join(kTableB1, table_b("B.2", "walker2d", 1e-4, 64, 96, 1.0, 0.25, 0.4, 25))});
  f.push_back({three_methods("mujoco/reacher"), join(kTableB1, table_b("B.3", "reacher", 3e-4, 64, 80, 1e-1, 5e-2, 1e-3, 1e2))});
  f.push_back({three_methods("mujoco/halfcheetah"),
               join(kTableB1, table_b("B.4", "halfcheetah", 5e-5, 32, 96, 1e-3, 5e-1, 1e-1, 1e3))});
  f.push_back({three_methods("mujoco/swimmer"), join(kTableB1, table_b("B.5", "swimmer", 5e-4, 64, 80, 1e-3, 5e-3, 1e-4, 5e1))});
  f.push_back({three_methods("mujoco/ant"), join(kTableB1, table_b("B.6", "ant", 5e-5, 64, 112, 1e-1, 5e-1, 5e-1, 5e1))});
  f.push_back({three_methods("quadcopter"), kTable45});
  return f;
}

// The presets the thesis has no table for, and why.
const std::map<std::string, std::string> kNotInATable = {
    {"ao/rewards/r1", "Appendix E.2's reward functions (TrainPresets.RewardPresetsAreAppendixE2)"},
    {"ao/rewards/r2", "Appendix E.2"}, {"ao/rewards/r3", "Appendix E.2"}, {"ao/rewards/r4", "Appendix E.2"},
    {"ao/rewards/r5", "Appendix E.2"}, {"ao/rewards/r6", "Appendix E.2"},
    {"mujoco/hopper", "an env-only file: the thesis trains no Hopper"},
    {"mujoco/ant", "env-only"}, {"mujoco/halfcheetah", "env-only"}, {"mujoco/reacher", "env-only"},
    {"mujoco/swimmer", "env-only"}, {"mujoco/walker2d", "env-only"},
    {"ao/imitation/oracle", "the teacher–student of issue 15, beyond the thesis"},
    {"ao/imitation/ppo", "its PPO fine-tuning (v50's values, a linear action)"}, {"ao/imitation/sapps", "fine-tuning"},
    {"ao/imitation/caps", "fine-tuning"}, {"ao/imitation/lipsnet_g", "fine-tuning"}, {"ao/imitation/lipsnet_l", "fine-tuning"},
    {"ao/pass/student", "a LEO pass (issue 15), beyond the thesis"}, {"ao/pass/ppo", "a LEO pass"}, {"ao/pass/sapps", "a LEO pass"},
    {"ao/pass/caps", "a LEO pass"}, {"ao/pass/lipsnet_g", "a LEO pass"}, {"ao/pass/lipsnet_l", "a LEO pass"},
    {"toy/reach/ppo", "the toy task that shows how a task is added (envs/toy/), not the thesis's"}, {"toy/reach", "env-only"},
    {"offpolicy/halfcheetah/ddpg", "the older SAC/DDPG/TD3 code (R§8), no thesis table"},
    {"offpolicy/halfcheetah/sac", "R§8"}, {"offpolicy/halfcheetah/sac_sapps", "R§8"},
    {"offpolicy/halfcheetah/td3", "R§8"}, {"offpolicy/halfcheetah/td3_sapps", "R§8"},
    {"quadcopter/hover", "the quadcopter env alone"}, {"quadcopter/hover_realistic", "the quadcopter env alone"},
    {"pipeline/quadcopter", "a sim → real → sim pipeline file"}, {"pipeline/quadcopter_crazyflie", "a pipeline file"},
    {"physical", "an AO env file"}, {"thesis", "the AO env of Table 6.1 (tests/envs)"},
};

std::string describe(const toml::node_view<const toml::node>& n) {
  std::ostringstream out;
  out << n;
  return out.str();
}

// The rows of `rows` that preset (with overrides) does not hold, one line each; counts the rows compared.
std::vector<std::string> mismatches(const std::string& preset, const std::vector<Row>& rows,
                                    const std::vector<std::string>& overrides, int& compared) {
  std::vector<std::string> out;
  const toml::table t = toml::parse(train_config_to_toml(load_train_config(preset, overrides, kConfigDir)));
  for (const Row& row : rows) {
    const std::string where = preset + ": Table " + row.table + ", " + row.hyperparameter + " (" + row.key + ")";
    if (std::string(row.key).empty()) {
      if (std::string(row.note).empty()) out.push_back(where + ": no key and no reason");
      continue;
    }
    const toml::node_view<const toml::node> node = t.at_path(row.key);
    bool same = false;
    if (const double* d = std::get_if<double>(&row.value))
      same = node.is_number() && node.value<double>().value() == *d;
    else if (const bool* b = std::get_if<bool>(&row.value))
      same = node.is_boolean() && node.value<bool>().value() == *b;
    else
      same = node.is_string() && node.value<std::string>().value() == std::get<std::string>(row.value);
    if (!same) out.push_back(where + ": the preset holds " + (node ? describe(node) : std::string("nothing")));
    ++compared;
  }
  return out;
}

TEST(ThesisTables, EveryPresetValueIsTheThesissTable) {
  std::set<std::string> checked;
  int compared = 0;
  for (const Family& family : families())
    for (const std::string& preset : family.presets) {
      checked.insert(preset);
      for (const std::string& m : mismatches(preset, family.rows, {}, compared)) ADD_FAILURE() << m;
    }
  // Every preset of configs/ is either checked here or named with its reason.
  for (const std::string& preset : train_config_presets(kConfigDir))
    EXPECT_TRUE(checked.count(preset) || kNotInATable.count(preset)) << preset << ": in no thesis table and not listed";
  EXPECT_EQ(checked.size(), 5u * 5 + 5 * 3 + 3);
  EXPECT_GT(compared, 700);
}

// A preset moved by one value is caught, by that row alone.
TEST(ThesisTables, AValueMovedFromTheTableIsNamed) {
  int compared = 0;
  const Family v500 = families()[2];
  const auto m = mismatches("ao/v500/caps", v500.rows, {"caps.lambda_t=0.4"}, compared);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_NE(m[0].find("Table 6.6, CAPS Regularization coefficient λ_T (caps.lambda_t): the preset holds 0.4"), std::string::npos)
      << m[0];
  EXPECT_EQ(mismatches("ao/v500/caps", v500.rows, {}, compared).size(), 0u);
}

}  // namespace
}  // namespace sapps
