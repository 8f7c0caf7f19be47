// Envs from preset names (exp/env_presets.hpp): a vector env's n envs share one model, and each
// behaves exactly as the env of the same index built on its own.
#include <gtest/gtest.h>

#include "envs/ao/ao_env.hpp"
#include "exp/env_presets.hpp"
#include "envs/ao/frame_stack.hpp"

namespace sapps {
namespace {

const std::string kConfigDir = SAPPS_CONFIG_DIR;

// Reset with `seed`, then three steps of a fixed action: the observations in order.
std::vector<double> trajectory(Env& env, uint64_t seed) {
  std::vector<double> obs, all;
  Info info;
  env.reset(seed, obs, info);
  all = obs;
  std::vector<double> a(size_t(env.action_space().size()), 0.3);
  Transition t;
  for (int k = 0; k < 3; ++k) {
    env.step(a, t);
    all.insert(all.end(), t.obs.begin(), t.obs.end());
  }
  return all;
}

TEST(EnvPresets, AVectorOfAoEnvsSharesOneSystem) {
  const std::vector<std::string> sets{"sim.precision=float32", "atmosphere.velocity=50"};
  PresetEnvs many = make_preset_envs("thesis", sets, kConfigDir, 3);
  ASSERT_EQ(many.envs.size(), 3u);
  EXPECT_EQ(many.kind, "ao");
  const AoSystem* system = &dynamic_cast<AoEnv&>(*many.envs[0]).system();
  for (size_t i = 1; i < many.envs.size(); ++i) EXPECT_EQ(&dynamic_cast<AoEnv&>(*many.envs[i]).system(), system) << i;
  for (int i = 0; i < 3; ++i) {
    PresetEnv one = make_preset_env("thesis", sets, kConfigDir, i);
    EXPECT_NE(&dynamic_cast<AoEnv&>(*one.env).system(), system);  // built on its own
    EXPECT_EQ(trajectory(*many.envs[size_t(i)], 5), trajectory(*one.env, 5)) << "env " << i;
  }
  // Different indices are different random streams.
  EXPECT_NE(trajectory(*many.envs[0], 0), trajectory(*many.envs[1], 0));
}

TEST(EnvPresets, FrameStackedAndQuadcopterVectorsMatchTheirSingleEnvs) {
  PresetEnvs stacked = make_preset_envs("thesis", {"sim.precision=float32"}, kConfigDir, 2, 3);
  ASSERT_NE(dynamic_cast<FrameStack*>(stacked.envs[1].get()), nullptr);
  EXPECT_EQ(trajectory(*stacked.envs[1], 2), trajectory(*make_preset_env("thesis", {"sim.precision=float32"}, kConfigDir, 1, 3).env, 2));
  PresetEnvs quad = make_preset_envs("quadcopter/hover", {}, kConfigDir, 2);
  EXPECT_EQ(quad.kind, "quadcopter");
  EXPECT_EQ(trajectory(*quad.envs[1], 4), trajectory(*make_preset_env("quadcopter/hover", {}, kConfigDir, 1).env, 4));
}

}  // namespace
}  // namespace sapps
