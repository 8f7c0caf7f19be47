// sapps tune: Optuna over training runs (tools/tune.py; Debian's python3-optuna). The config and the
// overrides are checked here first, so that a typo exits with code 2 before any trial.
#include <unistd.h>

#include <filesystem>
#include <memory>

#include "apps/cli.hpp"
#include "core/error.hpp"
#include "core/file_probe.hpp"
#include "exp/train_config_io.hpp"

namespace sapps::cli {

void add_tune_command(CLI::App& app) {
  struct Options {
    std::string config, out, storage, study = "sapps", pruner = "median", space;
    std::vector<std::string> sets;
    int trials = 20;
    long long seed = 0;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("tune", "hyperparameter search with Optuna, each trial a sapps train run, pruned on test metrics");
  cmd->add_option("--config", o->config, "training preset or .toml file")->required();
  cmd->add_option("--trials", o->trials, "trials to add to the study")->capture_default_str();
  cmd->add_option("--out", o->out, "folder: trial_<n>/ runs and study.db")->required();
  cmd->add_option("--storage", o->storage, "Optuna storage URL shared by many machines (default sqlite:///OUT/study.db)");
  cmd->add_option("--study", o->study, "study name")->capture_default_str();
  cmd->add_option("--seed", o->seed, "sampler seed and every trial's training seed")->capture_default_str();
  cmd->add_option("--pruner", o->pruner, "median | none | threshold:LOWER (on the per-epoch test metric)")->capture_default_str();
  cmd->add_option("--space", o->space, "JSON file {key: [log|float|int|choice, ...]} instead of the built-in space");
  cmd->add_option("--set", o->sets, "override a key in every trial: section.name=value (repeatable)");
  cmd->callback([o] {
    if (o->trials < 1) throw ConfigError("--trials", "must be >= 1");
    if (o->seed < 0) throw ConfigError("--seed", "must be >= 0");
    const TrainConfig c = load_train_config(o->config, o->sets, config_dir());
    if (!o->space.empty() && !names_regular_file(o->space)) throw FileError(o->space + ": no such search-space file");
    const std::string python = std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
    const std::string script = (std::filesystem::path(config_dir()) / ".." / "tools" / "tune.py").lexically_normal().string();
    std::vector<std::string> args = {python, script, "--sapps", this_binary(), "--config", o->config,
                                     "--kind", c.regulariser.kind, "--env", c.env.kind, "--trials", std::to_string(o->trials), "--out", o->out,
                                     "--study", o->study, "--seed", std::to_string(o->seed), "--pruner", o->pruner};
    if (!o->storage.empty()) args.push_back("--storage"), args.push_back(o->storage);
    if (!o->space.empty()) args.push_back("--space"), args.push_back(o->space);
    for (const auto& s : o->sets) args.push_back("--set"), args.push_back(s);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execvp(python.c_str(), argv.data());
    throw Error("tune: cannot start " + python + " (Debian's python3 with python3-optuna)");
  });
}

}  // namespace sapps::cli
