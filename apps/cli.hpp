#pragma once
// Shared pieces of the `sapps` command line: config options, JSON output, exit codes.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <memory>
#include <string>
#include <vector>

#include "envs/ao/ao_env.hpp"

namespace sapps::cli {

// Exit codes: 0 success, 1 internal failure, 2 bad input (config, action, file).
constexpr int kExitOk = 0, kExitFailure = 1, kExitBadInput = 2;

struct ConfigOptions {
  std::string config = "thesis";
  std::vector<std::string> sets;
};
// Adds --config (an AO env: its preset, or a training preset's env; `also` names further kinds the
// command takes) and repeated --set to a subcommand.
void add_config_options(CLI::App* app, ConfigOptions& options, const std::string& also = "");
// The running sapps executable (sweeps and tuning start more of it).
std::string this_binary();
// Loads the AO config of an AO preset, or of a training preset or file (names_training_config) with
// env.kind = ao, with the overrides applied (throws ConfigError).
AoConfig load_config(const ConfigOptions& options);
std::string config_dir();

// A single env of `config` (its own system, seeded by sim.seed), already reset.
std::unique_ptr<AoEnv> make_reset_env(const AoConfig& config);

// Prints the command's one JSON object on the last line of stdout.
void print_json(const nlohmann::json& j);

// The JSON line of a command-line usage error: {"error": message, "kind": CLI11's name of it, "key":
// the option it names, when it names one}.
nlohmann::json usage_error_json(const CLI::ParseError& e);

void add_env_commands(CLI::App& app);
void add_baseline_command(CLI::App& app);
void add_bench_commands(CLI::App& app);
void add_render_command(CLI::App& app);
void add_demo_command(CLI::App& app);
void add_train_commands(CLI::App& app);
// sapps config: a training config as resolved, as JSON.
void add_config_commands(CLI::App& app);
void add_pipeline_command(CLI::App& app);
void add_sweep_command(CLI::App& app);
void add_tune_command(CLI::App& app);
// After add_bench_commands (it adds `bench policy`).
void add_deploy_commands(CLI::App& app);
void add_report_command(CLI::App& app);

}  // namespace sapps::cli
