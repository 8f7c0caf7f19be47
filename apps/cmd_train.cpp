// sapps train / sapps eval: PPO (+ SAPPS, CAPS, LipsNet) on the AO env from a training config.
#include <malloc.h>
#include <unistd.h>

#include <iostream>
#include <memory>

#include "apps/cli.hpp"
#include "core/error.hpp"
#include "exp/train_config_io.hpp"
#include "exp/train_run.hpp"

namespace sapps::cli {

void add_train_commands(CLI::App& app) {
  struct TrainOptions {
    std::string config = "ao/v50/sapps";
    std::vector<std::string> sets;
    long long seed = 0;
    std::string out;
    bool resume = false;
    std::string init_from;
  };
  auto o = std::make_shared<TrainOptions>();
  auto* cmd = app.add_subcommand("train", "train a policy (PPO with SAPPS, CAPS or LipsNet) from a training config");
  cmd->add_option("--config", o->config, "training preset (e.g. ao/v50/sapps: configs/ao/v50/experiment.toml with the sapps method) or a .toml file")
      ->capture_default_str();
  cmd->add_option("--set", o->sets, "override a key: section.name=value (repeatable)");
  cmd->add_option("--seed", o->seed, "seed of the run (networks, envs, sampling)")->capture_default_str();
  cmd->add_option("--out", o->out, "output folder: config.toml, metrics.csv/.jsonl, checkpoint.pt, result.json")
      ->required();
  cmd->add_flag("--resume", o->resume, "continue the run in --out from its checkpoint");
  cmd->add_option("--init-from", o->init_from,
                  "start from another run's checkpoint.pt: its networks, Adam state and return statistics (PPO)");
  cmd->callback([o] {
    if (o->seed < 0) throw ConfigError("--seed", "must be >= 0");
    const TrainConfig c = load_train_config(o->config, o->sets, config_dir());
    const bool tty = ::isatty(STDERR_FILENO);
    print_json(run_training(c, uint64_t(o->seed), o->out, o->resume, std::cerr, tty, o->init_from));
  });

  struct EvalOptions {
    std::string checkpoint;
    int episodes = 0;
    long long seed = 0;
    std::vector<std::string> sets;
    bool per_episode = false;
  };
  auto e = std::make_shared<EvalOptions>();
  auto* ev = app.add_subcommand("eval", "deterministic test episodes of a checkpoint, beside the flat mirror");
  ev->add_option("--checkpoint", e->checkpoint, "checkpoint.pt of a run")->required();
  ev->add_option("--episodes", e->episodes, "test episodes (0: the config's eval.episodes)")->capture_default_str();
  ev->add_option("--seed", e->seed, "the run's seed (the test screens are seeded from it)")->capture_default_str();
  ev->add_option("--set", e->sets,
                 "change a test condition: an eval.*, atmosphere.*, pass.* or episode.* key, e.g. --set eval.seed_offset=1000000007 "
                 "--set atmosphere.screens=per_env for screens the run never saw (repeatable)");
  ev->add_flag("--per-episode", e->per_episode,
               "each episode's coupling, beside flat mirror, Shack-Hartmann and oracle on the same screens (and a "
               "pass's windows: test episode i flies window i mod pass.windows)");
  ev->callback([e] {
    if (e->episodes < 0) throw ConfigError("--episodes", "must be >= 0");
    print_json(evaluate_checkpoint(e->checkpoint, e->episodes, uint64_t(e->seed), config_dir(), e->sets, e->per_episode));
  });
}

}  // namespace sapps::cli
