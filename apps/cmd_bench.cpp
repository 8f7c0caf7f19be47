// sapps bench env: time env.step on one thread (warm-up excluded). --config names an env preset of
// any task (thesis, physical, a .toml file, mujoco/halfcheetah, quadcopter/hover, toy/reach: the
// task registry, exp/task_registry.hpp) or a training preset, whose AO env is timed.
#include <algorithm>
#include <memory>

#include "apps/cli.hpp"
#include "core/rng.hpp"
#include "core/timer.hpp"
#include "envs/ao/ao_env.hpp"
#include "exp/env_presets.hpp"
#include "exp/train_config_io.hpp"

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
  add_config_options(env_cmd, o->config, "; also the env presets of the other tasks (mujoco/TASK, quadcopter/NAME, toy/NAME)");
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
    // A training preset or file: its AO env (cli.cpp's load_config); anything else: the env preset's task.
    Timer build;
    PresetEnv p;
    if (names_training_config(o->config.config, config_dir())) {
      const AoConfig c = load_config(o->config);
      p.env = AoEnv::create(std::make_shared<const AoSystem>(c), 0, uint64_t(c.sim.seed));
      p.seed = uint64_t(c.sim.seed);
      p.facts = {{"precision", c.sim.precision}, {"velocity", c.atmosphere.velocity}};
    } else {
      p = make_preset_env(o->config.config, o->config.sets, config_dir());
    }
    const double construct_us = build.elapsed_us();
    nlohmann::json j = time_steps(*p.env, p.seed);
    j["construct_us"] = construct_us;
    j.update(p.facts);
    print_json(j);
  });
}

}  // namespace sapps::cli
