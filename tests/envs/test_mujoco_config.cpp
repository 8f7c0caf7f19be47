// MuJoCo env configs: presets load to each task's v4 defaults, the task's defaults are the starting
// point of a file's and the overrides' keys, errors name the key, TOML round-trips, the docs file
// is the generated reference.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "envs/mujoco/mujoco_config_io.hpp"
#include "tests/envs/mujoco_test_util.hpp"

#include "tests/support/generated_doc.hpp"

namespace sapps {
namespace {

const std::string kConfigDir = SAPPS_CONFIG_DIR;

MujocoConfig load(const std::string& name, const std::vector<std::string>& overrides = {}) {
  return load_mujoco_config(name, overrides, kConfigDir);
}

std::string key_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.key() + " | " + e.what();
  }
  return "(no error)";
}

TEST(MujocoConfig, EveryPresetIsItsTasksDefaults) {
  for (const std::string& task : mujoco_test::kTasks) {
    SCOPED_TRACE(task);
    const MujocoConfig c = load("mujoco/" + task);
    EXPECT_TRUE(mujoco_config_registry().differences(c, mujoco_defaults(task)).empty());
    EXPECT_EQ(c.task, task);
  }
  EXPECT_TRUE(std::isinf(load("mujoco/hopper").healthy_z_max));  // Hopper has no upper height bound
  EXPECT_EQ(load("mujoco/reacher").max_episode_steps, 50);
  EXPECT_EQ(load("mujoco/walker2d").frame_skip, 4);
}

TEST(MujocoConfig, OverridesApplyOnTopOfTheTasksDefaults) {
  // Switching the task by override takes that task's defaults, then the other overrides.
  const MujocoConfig c = load("mujoco/halfcheetah", {"mujoco.task=walker2d", "mujoco.ctrl_cost_weight=0.25"});
  EXPECT_EQ(c.task, "walker2d");
  EXPECT_EQ(c.frame_skip, 4);
  EXPECT_EQ(c.ctrl_cost_weight, 0.25);
  EXPECT_EQ(load("mujoco/ant", {"mujoco.use_contact_forces=true"}).use_contact_forces, true);
  EXPECT_TRUE(std::isinf(load("mujoco/walker2d", {"mujoco.healthy_z_max=inf"}).healthy_z_max));
}

TEST(MujocoConfig, BadValuesNameTheKey) {
  EXPECT_NE(key_of([] { load("mujoco/hopper", {"mujoco.task=humanoid"}); }).find("mujoco.task | "), std::string::npos);
  EXPECT_NE(key_of([] { load("mujoco/hopper", {"mujoco.frame_skip=0"}); }).find("in [1, 1000]"), std::string::npos);
  EXPECT_NE(key_of([] { load("mujoco/hopper", {"mujoco.frameskip=2"}); }).find("did you mean mujoco.frame_skip?"),
            std::string::npos);
  EXPECT_NE(key_of([] { load("mujoco/hopper", {"mujoco.ctrl_cost_weight=nan"}); }).find("mujoco.ctrl_cost_weight"),
            std::string::npos);
  EXPECT_NE(key_of([] { load("mujoco/walker2d", {"mujoco.healthy_z_min=3"}); }).find("must be <= mujoco.healthy_z_max"),
            std::string::npos);
  EXPECT_NE(key_of([] { load("mujoco/humanoid"); }).find("unknown MuJoCo preset; available: "), std::string::npos);
  // Longer than NAME_MAX: refused as unknown, not a std::filesystem exception.
  EXPECT_NE(key_of([] { load("mujoco/" + std::string(300, 'a')); }).find("unknown MuJoCo preset"), std::string::npos);
  EXPECT_NE(key_of([] { load(std::string(300, 'a') + ".toml"); }).find("no such config file"), std::string::npos);
}

TEST(MujocoConfig, TomlRoundTrips) {
  MujocoConfig c = load("mujoco/hopper", {"mujoco.reset_noise_scale=0.02", "mujoco.model_dir=/tmp/models"});
  const std::string path = (std::filesystem::temp_directory_path() / "sapps_mujoco_roundtrip.toml").string();
  std::ofstream(path) << mujoco_config_to_toml(c);
  const MujocoConfig back = load(path);
  EXPECT_TRUE(mujoco_config_registry().differences(c, back).empty());
  std::filesystem::remove(path);
}

TEST(MujocoConfigDocs, DocsFileIsTheGeneratedReference) {
  test::expect_generated_doc("docs/mujoco-config.md", mujoco_config_reference_markdown(), "SAPPS_REGENERATE_DOCS=1 <build>/tests/test_envs --gtest_filter=MujocoConfigDocs.*");
}

}  // namespace
}  // namespace sapps
