// sapps sweep: a config × a grid of overrides × seeds, run here (--local -j N) or on Slurm (--slurm).
#include <memory>

#include "apps/cli.hpp"
#include "core/error.hpp"
#include "exp/sweep.hpp"

namespace sapps::cli {

void add_sweep_command(CLI::App& app) {
  struct Options {
    SweepSpec spec;
    std::string seeds = "0";
    bool local = false, slurm = false;
    int jobs = 1, cpus = 2;
    std::string time, partition;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("sweep", "runs of a config over seeds and a grid of overrides: here or on Slurm");
  cmd->add_option("--config", o->spec.config, "training preset or .toml file")->required();
  cmd->add_option("--seeds", o->seeds, "seeds: 0-9, 0,3,5 or 1-3,7")->capture_default_str();
  cmd->add_option("--set", o->spec.sets, "override a key in every run: section.name=value (repeatable)");
  cmd->add_option("--set-grid", o->spec.grid, "a key and its values: section.name=v1,v2,... (repeatable; product)");
  cmd->add_option("--out", o->spec.out_dir, "sweep folder: sweep.json, <grid values>/s<seed>/ per run")->required();
  auto* local = cmd->add_flag("--local", o->local, "run the unfinished runs here, -j at a time");
  cmd->add_option("-j,--jobs", o->jobs, "concurrent runs with --local")->capture_default_str();
  auto* slurm = cmd->add_flag("--slurm", o->slurm, "write sweep.sbatch (an array job, one task per run)");
  cmd->add_option("--cpus-per-task", o->cpus, "--slurm: CPUs of each task")->capture_default_str();
  cmd->add_option("--time", o->time, "--slurm: time limit of each task (e.g. 04:00:00)");
  cmd->add_option("--partition", o->partition, "--slurm: partition");
  local->excludes(slurm);
  cmd->callback([o] {
    o->spec.seeds = parse_seeds(o->seeds);
    const std::vector<SweepRun> runs = write_sweep(o->spec, config_dir());
    nlohmann::json j;
    if (o->local) {
      j = run_sweep_locally(o->spec, runs, o->jobs, this_binary());
    } else {
      j = {{"runs", runs.size()}, {"out", o->spec.out_dir}};
      if (o->slurm) j["sbatch"] = write_slurm_script(o->spec, runs, this_binary(), o->cpus, o->time, o->partition);
    }
    print_json(j);
  });
}

}  // namespace sapps::cli
