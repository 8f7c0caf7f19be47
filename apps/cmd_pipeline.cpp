// sapps pipeline: training in stages that hand over the policy and its optimiser (sim → real → sim).
#include <unistd.h>

#include <iostream>
#include <memory>

#include "apps/cli.hpp"
#include "core/error.hpp"
#include "exp/pipeline.hpp"

namespace sapps::cli {

void add_pipeline_command(CLI::App& app) {
  struct Options {
    std::string pipeline;
    std::string base;
    std::vector<std::string> sets;
    long long seed = 0;
    std::string out;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("pipeline", "staged training, each stage from the previous one's policy and optimiser "
                                             "(quadcopter: sim -> real -> sim)");
  cmd->add_option("pipeline", o->pipeline, "pipeline name (quadcopter -> configs/pipeline/quadcopter.toml) or a .toml file")
      ->required();
  cmd->add_option("--base", o->base, "training config of every stage instead of the file's base (e.g. quadcopter/caps)");
  cmd->add_option("--set", o->sets, "override a key in every stage: section.name=value (repeatable)");
  cmd->add_option("--seed", o->seed, "seed of stage 1 (stage k uses seed + k - 1)")->capture_default_str();
  cmd->add_option("--out", o->out, "output folder: one folder per stage, pipeline.json, pipeline_metrics.csv")->required();
  cmd->callback([o] {
    if (o->seed < 0) throw ConfigError("--seed", "must be >= 0");
    const Pipeline p = load_pipeline(o->pipeline, config_dir());
    print_json(run_pipeline(p, o->base, o->sets, uint64_t(o->seed), o->out, config_dir(), std::cerr, ::isatty(STDERR_FILENO)));
  });
}

}  // namespace sapps::cli
