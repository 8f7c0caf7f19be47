// Bad model files name the file; bad actions name the index; bad configs name the key.
#include <filesystem>
#include <fstream>
#include <limits>

#include "core/error.hpp"
#include "tests/envs/mujoco_test_util.hpp"

namespace sapps {
namespace {
using namespace mujoco_test;

std::string message_of_load(const std::string& path, const std::string& task) {
  try {
    MujocoModel::load(path, task);
  } catch (const FileError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no FileError for " << path;
  return "";
}

TEST(MujocoErrors, MissingFile) {
  const std::string path = "/nonexistent/dir/half_cheetah.xml";
  EXPECT_NE(message_of_load(path, "halfcheetah").find(path), std::string::npos);
  MujocoConfig c = mujoco_defaults("halfcheetah");
  c.model_dir = "/nonexistent/dir";
  EXPECT_THROW(MujocoEnv::create(c), FileError);
}

TEST(MujocoErrors, MalformedXml) {
  const auto path = (std::filesystem::temp_directory_path() / "sapps_mujoco_malformed.xml").string();
  std::ofstream(path) << "<mujoco model=\"broken\"><worldbody><body name=\"a\"><geom type=\"sphere\"/></worldbody>";
  const std::string msg = message_of_load(path, "halfcheetah");
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
  EXPECT_GT(msg.size(), path.size() + 20) << msg;  // MuJoCo's parser message follows
  std::filesystem::remove(path);
}

TEST(MujocoErrors, WrongModelForTheTask) {
  const MujocoConfig c = mujoco_defaults("walker2d");
  const std::string dir = std::filesystem::path(mujoco_model_path(c)).parent_path().string();
  std::string msg = message_of_load(dir + "/hopper.xml", "walker2d");
  EXPECT_NE(msg.find("hopper.xml"), std::string::npos) << msg;
  EXPECT_NE(msg.find("nq = 6 (expected 9)"), std::string::npos) << msg;
  // Same sizes (9, 9, 6), other bodies.
  msg = message_of_load(dir + "/half_cheetah.xml", "walker2d");
  EXPECT_NE(msg.find("half_cheetah.xml"), std::string::npos) << msg;
  EXPECT_NE(msg.find("no body 'foot_left'"), std::string::npos) << msg;
  // A model loaded for another task.
  auto hopper = MujocoModel::load(dir + "/hopper.xml", "hopper");
  EXPECT_THROW(MujocoEnv::create(hopper, c), ConfigError);
}

TEST(MujocoErrors, BadActions) {
  auto env = make_env("hopper");
  std::vector<double> obs;
  Info info;
  env->reset(0, obs, info);
  Transition t;
  EXPECT_THROW(env->step({0.1, 0.2}, t), InputError);
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    try {
      env->step({0.1, 0.2, bad}, t);
      ADD_FAILURE() << "no InputError";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("action[2]"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(env->episode_step(), 0);  // rejected before anything moved
  EXPECT_EQ(env->data()->time, 0.0);
}

TEST(MujocoErrors, BadConfig) {
  try {
    mujoco_defaults("humanoid");
    ADD_FAILURE() << "no ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "mujoco.task");
  }
  MujocoConfig c = mujoco_defaults("ant");
  c.frame_skip = 0;
  try {
    MujocoEnv::create(c);
    ADD_FAILURE() << "no ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "mujoco.frame_skip");
  }
}

// $SAPPS_MUJOCO_MODELS replaces the shipped directory when model_dir is empty, not otherwise.
TEST(MujocoErrors, ModelDirectoryResolution) {
  MujocoConfig c = mujoco_defaults("halfcheetah");
  const std::string shipped = mujoco_model_path(c);
  EXPECT_EQ(std::filesystem::path(shipped).filename(), "half_cheetah.xml");
  EXPECT_TRUE(std::filesystem::exists(shipped)) << shipped;
  setenv("SAPPS_MUJOCO_MODELS", "/elsewhere", 1);
  EXPECT_EQ(mujoco_model_path(c), "/elsewhere/half_cheetah.xml");
  c.model_dir = "/mine";
  EXPECT_EQ(mujoco_model_path(c), "/mine/half_cheetah.xml");
  unsetenv("SAPPS_MUJOCO_MODELS");
  c.model_dir = "";
  EXPECT_EQ(mujoco_model_path(c), shipped);
}

}  // namespace
}  // namespace sapps
