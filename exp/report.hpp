#pragma once
// `sapps report`: the runs of one or more result folders, grouped by experiment (atmosphere mode,
// wind velocity, r0) and method (regulariser kind), as mean ± sample std over seeds of the final test
// metrics: the layout of the thesis's Table 6.7. Beside each experiment, optional reference rows: a
// classical controller (flat mirror, Shack–Hartmann) on the same seeded test screens.
//
// Torch-free on purpose (it lives in sapps_exp_config): the references go through a callback, so
// that the tests and this file never link the training code; apps/cmd_report.cpp passes
// evaluate_controller.
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "exp/train_config.hpp"

namespace sapps {

// The four test metrics of a run or of a controller on the test screens.
struct ReportMetrics {
  double coupling = 0;            // mean fibre coupling, a fraction (the tables show %)
  double action_fluctuation = 0;
  double return_mean = 0;
  double sm = 0;
  // The reference's sampled fluctuation of the training updates (result.json's
  // update_action_fluctuation, R§6.1: Table 6.7's column); NaN where a run has none.
  double update_fluctuation = std::numeric_limits<double>::quiet_NaN();
};

// Runs a controller ("flat", "shack-hartmann", ...) on the test screens of (config, seed);
// episodes = 0 means the config's eval.episodes.
using ReferenceEvaluator =
    std::function<ReportMetrics(const TrainConfig& c, uint64_t seed, const std::string& controller, int episodes)>;

struct ReportOptions {
  std::vector<std::string> references;  // controller names; empty: no reference rows
  int episodes = 0;                     // reference episodes per seed (0: the config's eval.episodes)
  ReferenceEvaluator evaluate;          // required when `references` is not empty
};

// Mean and sample standard deviation (ddof 1); std is NaN for a single value.
struct MeanStd {
  double mean = std::numeric_limits<double>::quiet_NaN();
  double std = std::numeric_limits<double>::quiet_NaN();
};
MeanStd mean_std(const std::vector<double>& values);

// One table row: a method's runs of one experiment, or a reference controller of one experiment.
struct ReportRow {
  std::string experiment;   // label, e.g. "dynamic v=50 m/s r0=0.1 m"
  std::string mode;         // atmosphere.mode
  double velocity = 0;      // atmosphere.velocity, m/s
  double r0 = 0;            // atmosphere.r0, m
  std::string kind;         // regulariser.kind, or the controller name of a reference row
  std::string method;       // "PPO", "PPO+SAPPS", ..., "flat mirror", "Shack–Hartmann"
  bool reference = false;
  int n = 0;                // runs (method rows) or distinct seeds (reference rows)
  std::vector<uint64_t> seeds;
  std::vector<std::string> runs;  // method rows: the run folders, in path order
  MeanStd coupling, action_fluctuation, return_mean, sm, update_fluctuation;
  // Method rows: coupling as a fraction of the experiment's Shack–Hartmann row (Figs. 6.6, 6.9), when
  // that reference is in the table: mean and std over seeds divided by its mean coupling.
  MeanStd of_shack_hartmann;
  int64_t steps = -1;       // method rows: fewest env steps of its runs; -1 for references
  double wall_s = std::numeric_limits<double>::quiet_NaN();  // method rows: mean training time
  int episodes = 0;         // reference rows: test episodes per seed
  std::vector<uint64_t> duplicate_seeds;  // method rows: seeds that more than one of its runs used
};

struct ReportTable {
  std::vector<ReportRow> groups;      // by experiment, then PPO, PPO+CAPS, PPO+SAPPS, LipsNet-G, LipsNet-L
  std::vector<ReportRow> references;  // by experiment, then in the order of ReportOptions::references
  std::vector<std::string> skipped;   // run folders without result.json (unfinished)
  std::vector<std::string> warnings;  // mixed configurations split into rows, duplicate seeds
};

// Runs of one experiment and method whose configurations differ in any key but the seed, the output
// folder, train.threads and train.checkpoint_every_epochs are reported as separate rows, each labelled
// with its values of the differing keys, and a warning says so; a seed used by several runs of one
// row is flagged (a warning and the row's duplicate_seeds).
//
// Finds the run folders (a folder with config.toml) in each of `dirs` (itself a run folder or searched
// recursively), reads config.toml with load_train_config(path, {}, config_dir) and result.json, groups
// and aggregates them, and evaluates the references on the distinct seeds of each experiment with the
// config of its first run (in path order). Throws FileError for a missing folder, no finished runs,
// or a malformed result.json (naming the file); ConfigError for a bad config.toml.
ReportTable build_report(const std::vector<std::string>& dirs, const ReportOptions& options,
                         const std::string& config_dir);

// The per-epoch logs (metrics.jsonl) of every run of the table's rows, as the plots read them: each
// line a JSON object of numbers (or null) with integer epoch and steps, epochs increasing. Throws
// FileError naming the file and line.
void check_run_logs(const ReportTable& t);

// The table for people: one row per method and experiment, then the references of that experiment.
std::string report_markdown(const ReportTable& t);
// One line per row (groups, then references), mean and std in separate columns, coupling as a fraction;
// numbers in the shortest form that reads back exactly.
std::string report_csv(const ReportTable& t);
// {"groups": [...], "references": [...], "skipped": [...]}; NaN (a single seed's std) as null.
nlohmann::json report_json(const ReportTable& t);

// "none" → "PPO", "sapps" → "PPO+SAPPS", "caps" → "PPO+CAPS", "lipsnet_g" → "LipsNet-G", ...
std::string method_label(const std::string& regulariser_kind);

}  // namespace sapps
