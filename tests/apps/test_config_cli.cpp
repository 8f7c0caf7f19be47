// `sapps config` through the binary: the resolved training config as one JSON object, every key of
// every section, overrides applied, bad keys refused (exit 2, the key named).
#include <gtest/gtest.h>

#include <sstream>

#include "exp/train_config_io.hpp"
#include "tests/support/cli_run.hpp"

namespace {

using sapps::test::run_cli;

TEST(ConfigCli, PrintsEveryKeyOfTheResolvedConfig) {
  const auto r = run_cli("config --config ao/quasi_static_dr0_5/sapps --set ppo.lr=1e-4");
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json& j = r.last;
  EXPECT_EQ(j["config"], "ao/quasi_static_dr0_5/sapps");
  EXPECT_EQ(j["ppo"]["lr"], 1e-4);                       // the override
  EXPECT_EQ(j["sapps"]["lambda"], 0.5);                  // the preset (Table 6.4)
  EXPECT_EQ(j["env"]["stack"], 5);
  EXPECT_EQ(j["atmosphere"]["screens"], "per_env");   // the env's sections too
  EXPECT_EQ(j["shack_hartmann"]["optics"], "reference");
  // As many keys as the config's own TOML has assignments.
  size_t keys = 0, lines = 0;
  for (const auto& [section, table] : j.items())
    if (table.is_object()) keys += table.size();
  std::istringstream toml(sapps::train_config_to_toml(
      sapps::load_train_config("ao/quasi_static_dr0_5/sapps", {"ppo.lr=1e-4"}, SAPPS_CONFIG_DIR)));
  for (std::string line; std::getline(toml, line);) lines += line.find(" = ") != std::string::npos && line[0] != '#';
  EXPECT_EQ(keys, lines);
  EXPECT_GT(keys, 100u);
}

TEST(ConfigCli, ABadKeyIsRefusedNamingIt) {
  const auto r = run_cli("config --config ao/v50/sapps --set ppo.lrr=1e-4");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_EQ(r.last.value("key", ""), "ppo.lrr") << r.out;
  const auto missing = run_cli("config --config ao/v51/sapps");
  EXPECT_EQ(missing.code, 2) << missing.out;
}


// One --config rule (issue 14): the env commands take a training preset too and use its env — the
// same env as its AO preset with the experiment's AO keys set by hand — and refuse one of another kind.
TEST(ConfigCli, EnvCommandsTakeATrainingPresetsEnv) {
  const auto from_training = run_cli("env probe --config ao/quasi_static_dr0_2/ppo --flat");
  ASSERT_EQ(from_training.code, 0) << from_training.out;
  const auto by_hand = run_cli(
      "env probe --config thesis --set sim.precision=float32 --set sim.seed=11 --set atmosphere.r0=0.25 "
      "--set episode.flat_mirror_at_reset=true --flat");
  ASSERT_EQ(by_hand.code, 0) << by_hand.out;
  EXPECT_EQ(from_training.last.dump(), by_hand.last.dump());
  const auto thesis = run_cli("env probe --config thesis --flat");
  EXPECT_NE(from_training.last["coupling"], thesis.last["coupling"]);  // r0 = 0.25 m did arrive
  // --set applies to the training config's env as it would to the training run.
  const auto overridden = run_cli("env probe --config ao/quasi_static_dr0_2/ppo --set atmosphere.r0=0.10 --flat");
  ASSERT_EQ(overridden.code, 0) << overridden.out;
  EXPECT_NE(overridden.last["coupling"], from_training.last["coupling"]);
  const auto mujoco = run_cli("env probe --config mujoco/walker2d/ppo --flat");
  EXPECT_EQ(mujoco.code, 2) << mujoco.out;
  EXPECT_EQ(mujoco.last.value("key", ""), "mujoco/walker2d/ppo") << mujoco.out;
  EXPECT_NE(mujoco.last.value("error", "").find("env.kind mujoco"), std::string::npos) << mujoco.out;
}

}  // namespace
