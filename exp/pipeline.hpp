#pragma once
// `sapps pipeline`: training runs in stages, each starting from the previous stage's networks,
// Adam state and return statistics (the thesis's sim → real → sim protocol for the quadcopter,
// R§7.4, where the reference needed hand edits between stages).
//
// A pipeline file (configs/pipeline/*.toml):
//   [pipeline]
//   base = "quadcopter/sapps"          # the training config every stage starts from
//   [[stage]]
//   name = "sim"                       # [a-z0-9_]+, unique; the stage's folder is <out>/<k>_<name>
//   set = ["train.total_steps=1000000"]  # overrides of this stage, before the command line's --set
//   [[stage]] ...
//
// Stage k (1-based) runs with seed + k − 1. A stage with result.json is done and skipped when the
// pipeline runs again; an unfinished simulated stage resumes from its checkpoint; an unfinished
// stage on a plant (which cannot be replayed) is kept as <folder>.failed-<n> and started again.
#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sapps {

struct PipelineStage {
  std::string name;
  std::vector<std::string> sets;
};

struct Pipeline {
  std::string file;  // where it was read from
  std::string base;  // training preset or .toml file
  std::vector<PipelineStage> stages;
};

// A pipeline name relative to config_dir/pipeline ("quadcopter" → configs/pipeline/quadcopter.toml)
// or a .toml path. Throws ConfigError naming the bad key (unknown keys, a missing base, no stages,
// a bad or repeated stage name, an override that is not "section.name=value").
Pipeline load_pipeline(const std::string& name_or_file, const std::string& config_dir);

// The pipeline files of config_dir/pipeline, by name.
std::vector<std::string> pipeline_presets(const std::string& config_dir);

// Runs the stages in order into out_dir. `sets` apply to every stage after the stage's own, and
// `base` (if not empty) replaces the file's. Every stage's config is loaded and checked before the
// first one starts. Writes out_dir/pipeline.json (returned) and out_dir/pipeline_metrics.csv: every
// stage's epochs on one axis of env steps.
nlohmann::json run_pipeline(const Pipeline& p, const std::string& base, const std::vector<std::string>& sets,
                            uint64_t seed, const std::string& out_dir, const std::string& config_dir,
                            std::ostream& progress, bool tty);

}  // namespace sapps
