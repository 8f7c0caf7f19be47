// Every kind of bad training configuration throws ConfigError naming the key (and, where there is
// one, the allowed range or values).
#include <gtest/gtest.h>

#include "tests/support/temp_config.hpp"

#include <functional>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "exp/train_config.hpp"
#include "exp/train_config_io.hpp"

namespace sapps {
namespace {

const std::string kConfigDir = SAPPS_CONFIG_DIR;

std::string write_temp(const std::string& text) { return testing_util::write_temp_config(text); }

// Runs f, which must throw ConfigError for `key` with every one of `phrases` in its message.
void expect_error(const std::function<void()>& f, const std::string& key, const std::vector<std::string>& phrases = {}) {
  try {
    f();
    ADD_FAILURE() << "no ConfigError for " << key;
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), key) << e.what();
    const std::string what = e.what();
    EXPECT_NE(what.find("'" + key + "'"), std::string::npos) << what;
    for (const std::string& p : phrases) EXPECT_NE(what.find(p), std::string::npos) << "'" << p << "' not in: " << what;
  }
}

void expect_override_error(const std::string& assignment, const std::string& key,
                           const std::vector<std::string>& phrases = {}) {
  expect_error([&] { load_train_config("ao/v50/ppo", {assignment}, kConfigDir); }, key, phrases);
}

void expect_file_error(const std::string& text, const std::string& key, const std::vector<std::string>& phrases = {}) {
  const std::string file = write_temp(text);
  expect_error([&] { load_train_config(file, {}, kConfigDir); }, key, phrases);
}

TEST(TrainConfigErrors, UnknownKeysSuggestTheClosest) {
  expect_override_error("ppo.lrr=1e-6", "ppo.lrr", {"unknown key", "did you mean ppo.lr?"});
  expect_override_error("train.env=4", "train.env", {"did you mean train.envs?"});
  expect_override_error("atmosphere.velocty=5", "atmosphere.velocty", {"did you mean atmosphere.velocity?"});
  expect_override_error("sapps.clip=0.1", "sapps.clip", {"did you mean ppo.clip?"});  // same name, other section
  expect_file_error("[ppo]\nentropy_coefficient = 0.1\n", "ppo.entropy_coefficient", {"the keys of [ppo] are:", "ent_coef"});
  expect_file_error("[atmosphere]\nvelocty = 5.0\n", "atmosphere.velocty", {"did you mean atmosphere.velocity?", ":2:1)"});
  expect_file_error("[optimiser]\nlearning_rate_of_everything = 1\n", "optimiser.learning_rate_of_everything",
                    {"the sections are:", "[ppo]", "[atmosphere]"});
  expect_file_error("lr = 1e-6\n", "lr");
  expect_file_error("ppo = 1\n", "ppo", {"is a section"});
  expect_file_error("[ppo]\nlr = 1e-6\n[ppo.sub]\nx = 1\n", "ppo.sub", {"unknown key"});  // sections do not nest
  expect_file_error("[ppo]\nlr = { value = 1e-6 }\n", "ppo.lr", {"expected a float (an integer is accepted), got a table"});
}

TEST(TrainConfigErrors, WrongTypes) {
  expect_file_error("[ppo]\nlr = \"fast\"\n", "ppo.lr", {"expected a float (an integer is accepted), got a string", ":2:6)"});
  expect_file_error("[train]\nenvs = 50.0\n", "train.envs", {"expected an integer, got a float"});
  expect_file_error("[ppo]\nvalue_clip = 1\n", "ppo.value_clip", {"expected a boolean"});
  expect_file_error("[regulariser]\nkind = 1\n", "regulariser.kind", {"expected a string"});
  expect_file_error("[network]\nhidden = [320, 320]\n", "network.hidden", {"got an array"});
  expect_file_error("[atmosphere]\nvelocity = \"fast\"\n", "atmosphere.velocity", {"got a string"});  // an AO key
  expect_override_error("train.envs=abc", "train.envs", {"expected an integer, got 'abc'"});
  expect_override_error("train.envs=5.5", "train.envs", {"expected an integer"});
  expect_override_error("ppo.norm_adv=1", "ppo.norm_adv", {"expected a boolean"});
  expect_override_error("ppo.lr=fast", "ppo.lr", {"expected a float"});
  expect_override_error("train.total_steps=99999999999999999999", "train.total_steps", {"too large"});
}

TEST(TrainConfigErrors, OutOfRangeNamesTheRange) {
  expect_override_error("ppo.lr=0", "ppo.lr", {"must be in (0, 1], got 0"});
  expect_override_error("ppo.lr=2", "ppo.lr", {"in (0, 1]"});
  expect_override_error("ppo.clip=1", "ppo.clip", {"in (0, 1)"});
  expect_override_error("ppo.gamma=1.5", "ppo.gamma", {"in [0, 1]"});
  expect_override_error("train.envs=0", "train.envs", {"in [1, 4096], got 0"});
  expect_override_error("train.envs=5000", "train.envs", {"in [1, 4096]"});
  expect_override_error("train.threads=300", "train.threads", {"in [1, 256]"});
  expect_override_error("eval.episodes=0", "eval.episodes", {"in [1, 100000]"});
  expect_override_error("eval.seed_offset=-1", "eval.seed_offset", {"in [0, "});
  expect_override_error("env.stack=0", "env.stack", {"in [1, 64]"});
  expect_override_error("sapps.eta=0", "sapps.eta", {"in (0, 1]"});
  expect_override_error("ppo.lr=nan", "ppo.lr");
  expect_file_error("[ppo]\nlr = inf\n", "ppo.lr", {"in (0, 1]"});
  expect_override_error("atmosphere.velocity=600", "atmosphere.velocity", {"in [0, 500]"});  // an AO key
  expect_file_error("[atmosphere]\nr0 = -0.1\n", "atmosphere.r0", {"> 0"});
}

TEST(TrainConfigErrors, BadEnumValuesListTheAllowedOnes) {
  expect_override_error("regulariser.kind=lipsnet", "regulariser.kind",
                        {"one of none|sapps|caps|lipsnet_g|lipsnet_l", "got \"lipsnet\""});
  expect_override_error("sapps.epsilon=gaussian", "sapps.epsilon", {"one of half_normal|constant"});
  expect_override_error("sapps.distance=l2", "sapps.distance", {"one of frame_mean|full"});
  expect_override_error("caps.noise_on=actions", "caps.noise_on", {"one of observations|state"});
  expect_override_error("network.kind=cnn", "network.kind", {"one of ao|mlp"});
  expect_override_error("network.activation=gelu", "network.activation", {"one of tanh|relu"});
  expect_override_error("ppo.action_bound_method=tanh", "ppo.action_bound_method", {"one of clip|none"});
  expect_file_error("[regulariser]\nkind = \"SAPPS\"\n", "regulariser.kind", {"one of none|sapps"});
  expect_override_error("atmosphere.mode=static", "atmosphere.mode", {"quasi_static"});  // an AO key
}

TEST(TrainConfigErrors, UnknownPresets) {
  expect_error([] { load_train_config("ao/v51/sapps", {}, kConfigDir); }, "ao/v51/sapps",
               {"unknown training preset", "ao/v50/sapps", "ao/quasi_static_dr0_2/ppo"});
  expect_error([] { load_train_config("thesis2", {}, kConfigDir); }, "thesis2", {"unknown training preset"});
  expect_error([] { load_train_config("/nonexistent/run.toml", {}, kConfigDir); }, "/nonexistent/run.toml",
               {"no such config file"});
  // The AO preset the file (or an override) names.
  expect_override_error("env.preset=thesiss", "env.preset", {"unknown AO preset", "physical, thesis"});
  expect_file_error("[env]\npreset = \"hcipy\"\n", "env.preset", {"unknown AO preset"});
  expect_file_error("[env]\npreset = 5\n", "env.preset", {"expected a string"});
  // A name the file system refuses (longer than NAME_MAX; found by the train_config fuzzer, where
  // std::filesystem threw instead) is an unknown preset or file like any other.
  const std::string too_long(300, 'a');
  expect_override_error("env.preset=" + too_long, "env.preset", {"unknown AO preset"});
  expect_error([&] { load_train_config(too_long, {}, kConfigDir); }, too_long, {"unknown training preset"});
  expect_error([&] { load_train_config("ao/" + too_long + "/sapps", {}, kConfigDir); }, "ao/" + too_long + "/sapps",
               {"unknown training preset"});
  expect_error([&] { load_train_config(too_long + ".toml", {}, kConfigDir); }, too_long + ".toml",
               {"no such config file"});
}

TEST(TrainConfigErrors, MalformedInput) {
  expect_override_error("ppo.lr", "ppo.lr", {"malformed override"});
  expect_override_error("=3", "", {"no key"});
  const std::string file = write_temp("[ppo\nlr = 1\n");
  expect_error([&] { load_train_config(file, {}, kConfigDir); }, file, {"malformed TOML", "line 1"});
}

TEST(TrainConfigErrors, CrossKeyChecks) {
  // 400 steps per collect over 50 envs: 8 each; 410 cannot be shared out.
  expect_override_error("ppo.steps_per_collect=410", "ppo.steps_per_collect", {"multiple of train.envs", "410", "50"});
  expect_override_error("train.envs=64", "ppo.steps_per_collect", {"multiple of train.envs"});
  expect_override_error("train.steps_per_epoch=3000", "train.steps_per_epoch", {"multiple of ppo.steps_per_collect"});
  expect_override_error("train.total_steps=3199", "train.total_steps", {">= train.steps_per_epoch = 3200"});
  expect_override_error("network.max_action=0", "network.max_action", {"network.kind = ao"});
  EXPECT_NO_THROW(load_train_config("ao/v50/ppo", {"network.kind=mlp", "network.max_action=0"}, kConfigDir));
  expect_error([] { load_train_config("ao/v50/lipsnet_g", {"network.kind=mlp"}, kConfigDir); }, "regulariser.kind",
               {"network.kind = ao"});
  // The integrator's offset reads the AO state's action history, and only the [network] actor has it.
  expect_error([] { load_train_config("ao/v50/ppo", {"network.kind=mlp", "network.max_action=0", "network.mean_offset=last_action"}, kConfigDir); },
               "network.mean_offset", {"network.kind = ao"});
  expect_error([] { load_train_config("offpolicy/halfcheetah/sac", {"network.mean_offset=last_action"}, kConfigDir); },
               "network.mean_offset", {"[offpolicy]"});
  EXPECT_NO_THROW(load_train_config("ao/imitation/oracle", {"network.mean_offset=last_action"}, kConfigDir));
  // Consistent changes pass: 40 envs × 10 steps, 4 collects per epoch.
  EXPECT_NO_THROW(load_train_config("ao/v50/ppo", {"train.envs=40", "train.steps_per_epoch=1600", "train.total_steps=1600"},
                                    kConfigDir));
}

// A struct filled in code is checked too, including its AO part.
TEST(TrainConfigErrors, ValidateChecksStructsBuiltInCode) {
  const TrainConfig good = load_train_config("ao/v50/sapps", {}, kConfigDir);
  EXPECT_NO_THROW(validate_train_config(good));
  TrainConfig c = good;
  c.ppo.lr = -1;
  expect_error([&] { validate_train_config(c); }, "ppo.lr", {"in (0, 1]"});
  c = good;
  c.regulariser.kind = "lipschitz";
  expect_error([&] { validate_train_config(c); }, "regulariser.kind", {"one of"});
  c = good;
  c.train.threads = 0;
  expect_error([&] { validate_train_config(c); }, "train.threads");
  c = good;
  c.ao.atmosphere.velocity = -5;
  expect_error([&] { validate_train_config(c); }, "atmosphere.velocity");
  c = good;
  c.train.total_steps = 100;
  expect_error([&] { validate_train_config(c); }, "train.total_steps");
}

}  // namespace
}  // namespace sapps
