// sapps report: the runs of result folders as the thesis's Table 6.7 (mean ± std over seeds), with the
// flat mirror and Shack–Hartmann on the same test screens beside each experiment.
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>

#include "apps/cli.hpp"
#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "exp/report.hpp"
#include "exp/train_run.hpp"

namespace sapps::cli {

namespace {

// "flat,shack-hartmann" → {"flat", "shack-hartmann"}; "none" → {}.
std::vector<std::string> parse_references(const std::string& text) {
  if (text == "none") return {};
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string name; std::getline(ss, name, ',');) {
    if (name != "flat" && name != "shack-hartmann" && name != "spgd" && name != "oracle")
      throw ConfigError("--references", "'" + name + "' is not one of flat|shack-hartmann|spgd|oracle, or none");
    out.push_back(name);
  }
  if (out.empty()) throw ConfigError("--references", "empty: give controller names or none");
  return out;
}

void write_output(const std::string& path, const std::string& text) {
  const auto parent = std::filesystem::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty()) std::filesystem::create_directories(parent, ec);
  if (ec) throw FileError(parent.string() + ": cannot create: " + ec.message());
  write_file_atomically(path, text);
}

}  // namespace

void add_report_command(CLI::App& app) {
  struct ReportArgs {
    std::vector<std::string> dirs;
    std::string out;
    std::string references = "flat,shack-hartmann";
    int episodes = 0;
  };
  auto o = std::make_shared<ReportArgs>();
  auto* cmd = app.add_subcommand("report", "table of runs over seeds (mean ± std per experiment and method)");
  cmd->add_option("dirs", o->dirs, "run folders, or folders searched recursively for run folders")->required();
  cmd->add_option("--out", o->out, "also write PREFIX.md and PREFIX.csv");
  cmd->add_option("--references", o->references, "controllers on the same test screens (comma-separated), or none")
      ->capture_default_str();
  cmd->add_option("--episodes", o->episodes, "reference test episodes per seed (0: the config's eval.episodes)")
      ->capture_default_str();
  cmd->callback([o] {
    if (o->episodes < 0) throw ConfigError("--episodes", "must be >= 0");
    ReportOptions options;
    options.references = parse_references(o->references);
    options.episodes = o->episodes;
    options.evaluate = [](const TrainConfig& c, uint64_t seed, const std::string& controller, int episodes) {
      const EvalResult r = evaluate_controller(c, seed, controller, episodes);
      // evaluate_controller records no RL actions (zeros), so the action metrics say nothing here.
      const double none = std::numeric_limits<double>::quiet_NaN();
      return ReportMetrics{r.coupling_mean, none, r.return_mean, none};
    };
    const ReportTable t = build_report(o->dirs, options, config_dir());
    const std::string md = report_markdown(t);
    std::cout << md;
    if (!o->out.empty()) {
      write_output(o->out + ".md", md);
      write_output(o->out + ".csv", report_csv(t));
    }
    print_json(report_json(t));
  });
}

}  // namespace sapps::cli
