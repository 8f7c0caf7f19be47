// sapps report: the runs of result folders as the thesis's Table 6.7 (mean ± std over seeds), with the
// flat mirror and Shack–Hartmann on the same test screens beside each experiment.
#include <cstdlib>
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

ReportTable make_report(const std::vector<std::string>& dirs, const std::string& references, int episodes) {
  if (episodes < 0) throw ConfigError("--episodes", "must be >= 0");
  ReportOptions options;
  options.references = parse_references(references);
  options.episodes = episodes;
  options.evaluate = [](const TrainConfig& c, uint64_t seed, const std::string& controller, int n) {
    const EvalResult r = evaluate_controller(c, seed, controller, n);
    // evaluate_controller records no RL actions (zeros), so the action metrics say nothing here.
    const double none = std::numeric_limits<double>::quiet_NaN();
    return ReportMetrics{r.coupling_mean, none, r.return_mean, none};
  };
  ReportTable t = build_report(dirs, options, config_dir());
  for (const auto& w : t.warnings) std::cerr << "warning: " << w << "\n";
  return t;
}

// tools/plot_runs.py through Debian's python (SAPPS_PYTHON overrides) on the report's JSON.
void plot(const ReportTable& t, const std::string& out_png) {
  check_run_logs(t);
  const std::string json_path = out_png + ".report.json";
  write_output(json_path, report_json(t).dump() + "\n");
  const char* env_python = std::getenv("SAPPS_PYTHON");
  const std::string python = env_python ? env_python : (std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3");
  const std::string script = (std::filesystem::path(config_dir()) / ".." / "tools" / "plot_runs.py").lexically_normal().string();
  auto quote = [](const std::string& s) {
    std::string q = "'";
    for (char ch : s) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
    return q + "'";
  };
  const std::string cmd = quote(python) + " " + quote(script) + " " + quote(json_path) + " " + quote(out_png);
  const int status = std::system(cmd.c_str());
  std::filesystem::remove(json_path);
  if (status != 0)
    throw Error("plot: " + script + " failed (exit status " + std::to_string(status) + "); it needs matplotlib (Debian's python3-matplotlib)");
}

}  // namespace

void add_report_command(CLI::App& app) {
  struct ReportArgs {
    std::vector<std::string> dirs;
    std::string out;
    std::string references = "flat,shack-hartmann";
    int episodes = 0;
    bool plot = false;
  };
  auto o = std::make_shared<ReportArgs>();
  auto* cmd = app.add_subcommand("report", "table of runs over seeds (mean ± std per experiment and method)");
  cmd->add_option("dirs", o->dirs, "run folders, or folders searched recursively for run folders")->required();
  cmd->add_option("--out", o->out, "also write PREFIX.md and PREFIX.csv");
  cmd->add_option("--references", o->references, "controllers on the same test screens (comma-separated), or none")
      ->capture_default_str();
  cmd->add_option("--episodes", o->episodes, "reference test episodes per seed (0: the config's eval.episodes)")
      ->capture_default_str();
  cmd->add_flag("--plot", o->plot, "also draw PREFIX.png (sapps plot) and embed it in PREFIX.md; needs --out");
  cmd->callback([o] {
    if (o->plot && o->out.empty()) throw ConfigError("--plot", "needs --out PREFIX (the figure is PREFIX.png)");
    const ReportTable t = make_report(o->dirs, o->references, o->episodes);
    std::string md = report_markdown(t);
    if (o->plot) {
      plot(t, o->out + ".png");
      md += "\n![learning curves: mean ± std over seeds](" + std::filesystem::path(o->out + ".png").filename().string() + ")\n";
    }
    std::cout << md;
    if (!o->out.empty()) {
      write_output(o->out + ".md", md);
      write_output(o->out + ".csv", report_csv(t));
    }
    print_json(report_json(t));
  });

  struct PlotArgs {
    std::vector<std::string> dirs;
    std::string out;
    std::string references = "flat,shack-hartmann";
    int episodes = 0;
  };
  auto p = std::make_shared<PlotArgs>();
  auto* pc = app.add_subcommand("plot", "learning curves of runs (mean ± std over seeds per method, controllers as lines)");
  pc->add_option("dirs", p->dirs, "run folders, or folders searched recursively for run folders")->required();
  pc->add_option("--out", p->out, "the PNG to write")->required();
  pc->add_option("--references", p->references, "controllers drawn as lines (comma-separated), or none")->capture_default_str();
  pc->add_option("--episodes", p->episodes, "reference test episodes per seed (0: the config's eval.episodes)")
      ->capture_default_str();
  pc->callback([p] {
    const ReportTable t = make_report(p->dirs, p->references, p->episodes);
    plot(t, p->out);
    print_json({{"out", p->out}, {"experiments", t.groups.size()}});
  });
}

}  // namespace sapps::cli
