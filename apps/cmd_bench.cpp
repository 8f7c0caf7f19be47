// sapps bench env: time env.step on one thread (warm-up excluded). --config names an AO preset
// (thesis, physical, a .toml file), a MuJoCo one (mujoco/halfcheetah, ...) or a quadcopter one
// (quadcopter/hover, quadcopter/hover_realistic).
#include <algorithm>
#include <memory>

#include "apps/cli.hpp"
#include "core/rng.hpp"
#include "core/timer.hpp"
#include "envs/ao_env.hpp"
#include "envs/mujoco_config_io.hpp"
#include "envs/mujoco_env.hpp"
#include "envs/quadcopter_config_io.hpp"
#include "envs/quadcopter_env.hpp"

namespace sapps::cli {

void add_bench_commands(CLI::App& app) {
  struct Options {
    ConfigOptions config;
    int steps = 2000;
    int warmup = 200;
  };
  auto o = std::make_shared<Options>();
  auto* bench = app.add_subcommand("bench", "speed measurements");
  bench->require_subcommand(1);
  auto* env_cmd = bench->add_subcommand("env", "microseconds per env.step, one thread");
  add_config_options(env_cmd, o->config, "; also mujoco/TASK and quadcopter/NAME env presets");
  env_cmd->add_option("--steps", o->steps, "timed steps")->capture_default_str();
  env_cmd->add_option("--warmup", o->warmup, "untimed steps first")->capture_default_str();
  env_cmd->callback([o] {
    // One timing loop for any env: random actions in [-1, 1], a reset when an episode ends.
    auto time_steps = [&](Env& env, uint64_t seed) {
      std::vector<double> obs;
      Info info;
      env.reset(seed, obs, info);
      Rng rng(seed, 99);
      std::vector<double> action(env.action_space().size());
      Transition t;
      std::vector<double> times;
      for (int s = 0; s < o->warmup + o->steps; ++s) {
        for (double& a : action) a = rng.uniform(-1, 1);
        Timer timer;
        env.step(action, t);
        const double us = timer.elapsed_us();
        if (s >= o->warmup) times.push_back(us);
        if (t.terminated || t.truncated) env.reset(std::nullopt, obs, info);
      }
      std::sort(times.begin(), times.end());
      double total = 0;
      for (double v : times) total += v;
      return nlohmann::json{{"us_per_step_median", times[times.size() / 2]},
                            {"us_per_step_p90", times[size_t(0.9 * (times.size() - 1))]},
                            {"steps_per_s", 1e6 * double(times.size()) / total},
                            {"steps", int(times.size())}};
    };
    if (o->config.config.rfind("mujoco/", 0) == 0) {
      const MujocoConfig c = load_mujoco_config(o->config.config, o->config.sets, config_dir());
      Timer build;
      auto env = MujocoEnv::create(c, 0, 0);
      const double construct_us = build.elapsed_us();
      nlohmann::json j = time_steps(*env, 0);
      j["construct_us"] = construct_us;
      j["task"] = c.task;
      print_json(j);
      return;
    }
    if (o->config.config.rfind("quadcopter/", 0) == 0) {
      const QuadcopterConfig c = load_quadcopter_config(o->config.config, o->config.sets, config_dir());
      QuadcopterEnv env(c, 0);
      nlohmann::json j = time_steps(env, uint64_t(c.sim.seed));
      j["realistic"] = c.realistic.enabled;
      print_json(j);
      return;
    }
    const AoConfig c = load_config(o->config);
    Timer build;
    auto system = std::make_shared<const AoSystem>(c);
    auto env = AoEnv::create(system, 0, uint64_t(c.sim.seed));
    const double construct_us = build.elapsed_us();
    nlohmann::json j = time_steps(*env, uint64_t(c.sim.seed));
    j["construct_us"] = construct_us;
    j["precision"] = c.sim.precision;
    j["velocity"] = c.atmosphere.velocity;
    print_json(j);
  });
}

}  // namespace sapps::cli
