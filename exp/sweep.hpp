#pragma once
// `sapps sweep`: a training config × a grid of overrides × seeds, expanded deterministically into
// run folders, then run here with a process pool (--local -j N) or on Slurm as an `sbatch --array`
// script whose task index selects one run (--slurm). Each run writes its own folder (config.toml,
// metrics, result.json), so `sapps report DIR` aggregates whatever has finished; finished runs are
// skipped and unfinished ones resumed when the sweep runs again.
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sapps {

struct SweepSpec {
  std::string config;                      // training preset or .toml file
  std::vector<std::string> sets;           // applied to every run
  std::vector<std::string> grid;           // "key=v1,v2,..." each; the first key varies slowest
  std::vector<uint64_t> seeds;
  std::string out_dir;
};

struct SweepRun {
  int index = 0;
  uint64_t seed = 0;
  std::string dir;                          // out_dir/<key=value,...>/s<seed>
  std::vector<std::string> sets;            // spec.sets, then this run's grid values
};

// "0-9", "0,3,5", "1-3,7" → seeds (ConfigError naming --seeds otherwise).
std::vector<uint64_t> parse_seeds(const std::string& text);

// The runs in order; every run's config is loaded and checked (ConfigError naming the key).
std::vector<SweepRun> expand_sweep(const SweepSpec& spec, const std::string& config_dir);

// Writes out_dir/sweep.json (the spec and its runs) and returns the runs.
std::vector<SweepRun> write_sweep(const SweepSpec& spec, const std::string& config_dir);

// Runs the unfinished runs with up to `jobs` `sapps train` processes of `binary` at once; each run's
// output goes to <dir>.log. Returns {runs, finished_before, ran, failed: [dirs]}.
nlohmann::json run_sweep_locally(const SweepSpec& spec, const std::vector<SweepRun>& runs, int jobs,
                                 const std::string& binary);

// Writes out_dir/sweep.sbatch: an array job of runs.size() tasks, task k = run k (a finished run
// exits at once, an unfinished one resumes). Returns its path.
std::string write_slurm_script(const SweepSpec& spec, const std::vector<SweepRun>& runs, const std::string& binary,
                               int cpus_per_task, const std::string& time_limit, const std::string& partition);

}  // namespace sapps
