#include "exp/report.hpp"

#include <algorithm>
#include <charconv>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

#include "core/error.hpp"
#include "exp/config_diff.hpp"
#include "exp/task_config.hpp"
#include "exp/train_config_io.hpp"

namespace sapps {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The order of the thesis's table; kinds not listed here follow, by name.
const std::vector<std::string> kMethodOrder = {"none", "caps", "sapps", "lipsnet_g", "lipsnet_l"};

struct Run {
  std::string path;
  TrainConfig config;
  ReportMetrics metrics;
  int64_t steps = 0;
  double wall_s = 0;
  uint64_t seed = 0;
  std::string toml;     // the configuration as train_config_to_toml writes it (defaults filled in)
  std::string variant;  // "pipeline 2_real" for a pipeline's stage, "sweep ppo.lr=1e-3" for a sweep's grid point, else ""
};

// AO: mode (and the algorithm when not PPO), velocity, r0. Other envs: their name (and the algorithm),
// velocity and r0 -1. So PPO+SAPPS and SAC+SAPPS never share a row.
using ExperimentKey = std::tuple<std::string, double, double>;

// A pipeline's stages and a sweep's grid points are experiments of their own: "pipeline 2_real: plant",
// "sweep ppo.lr=1e-3: quadcopter".
ExperimentKey experiment_of(const TrainConfig& c, const std::string& variant) {
  const std::string algo = (c.train.algorithm == "ppo" ? "" : " " + c.train.algorithm);
  if (!variant.empty()) {
    ExperimentKey k = experiment_of(c, "");
    std::get<0>(k) = variant + ": " + std::get<0>(k);
    return k;
  }
  const TaskConfig::Experiment e = task_config(c.env.kind).experiment(c);
  return {e.name + algo, e.velocity, e.r0};
}

std::string experiment_label(const ExperimentKey& k) {
  if (std::get<1>(k) < 0) return std::get<0>(k);
  char buf[160];
  std::snprintf(buf, sizeof buf, "%s v=%g m/s r0=%g m", std::get<0>(k).c_str(), std::get<1>(k), std::get<2>(k));
  return buf;
}

size_t method_rank(const std::string& kind) {
  return size_t(std::find(kMethodOrder.begin(), kMethodOrder.end(), kind) - kMethodOrder.begin());
}

std::string reference_label(const std::string& controller) {
  if (controller == "flat") return "flat mirror";
  if (controller == "shack-hartmann") return "Shack–Hartmann";
  return controller;
}

// A run folder is one with config.toml (run_training writes it first); anything else is searched.
// Symbolic links below the given folders are not followed, so that a link cycle cannot recurse.
void find_run_folders(const fs::path& dir, std::vector<fs::path>& out) {
  if (fs::is_regular_file(dir / "config.toml")) {
    out.push_back(dir);
    return;
  }
  std::error_code ec;
  std::vector<fs::path> subdirs;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
    if (!it->is_symlink() && it->is_directory()) subdirs.push_back(it->path());
  if (ec) throw FileError(dir.string() + ": cannot list: " + ec.message());
  std::sort(subdirs.begin(), subdirs.end());
  for (const auto& d : subdirs) find_run_folders(d, out);
}

// A number of result.json: null (a metric the env does not have) reads as NaN.
double number_field(const nlohmann::json& j, const std::string& key, const std::string& file) {
  if (!j.contains(key)) throw FileError(file + ": missing key '" + key + "'");
  const auto& v = j[key];
  if (v.is_null()) return kNaN;
  if (!v.is_number()) throw FileError(file + ": key '" + key + "' is not a number");
  return v.get<double>();
}

uint64_t unsigned_field(const nlohmann::json& j, const std::string& key, const std::string& file) {
  if (!j.contains(key)) throw FileError(file + ": missing key '" + key + "'");
  const auto& v = j[key];
  if (!v.is_number_unsigned()) throw FileError(file + ": key '" + key + "' is not a non-negative integer");
  return v.get<uint64_t>();
}

void read_result(const std::string& file, Run& run) {
  std::ifstream in(file);
  if (!in) throw FileError(file + ": cannot open");
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded()) throw FileError(file + ": malformed JSON");
  if (!j.is_object()) throw FileError(file + ": not a JSON object");
  run.metrics.coupling = number_field(j, "test_coupling_mean", file);
  run.metrics.action_fluctuation = number_field(j, "test_action_fluctuation", file);
  run.metrics.return_mean = number_field(j, "test_return", file);
  run.metrics.sm = number_field(j, "test_sm", file);
  if (j.contains("update_action_fluctuation")) run.metrics.update_fluctuation = number_field(j, "update_action_fluctuation", file);
  run.steps = int64_t(unsigned_field(j, "steps", file));
  run.wall_s = number_field(j, "wall_s", file);
  run.seed = unsigned_field(j, "seed", file);
}

ReportRow row_for(const ExperimentKey& k) {
  ReportRow r;
  r.experiment = experiment_label(k);
  r.mode = std::get<0>(k);
  r.velocity = std::get<1>(k);
  r.r0 = std::get<2>(k);
  return r;
}

// Aggregates the four metrics of `m` into the row.
void aggregate(const std::vector<ReportMetrics>& m, ReportRow& r) {
  std::vector<double> coupling, fluctuation, ret, sm, sampled;
  for (const auto& x : m) {
    coupling.push_back(x.coupling);
    fluctuation.push_back(x.action_fluctuation);
    ret.push_back(x.return_mean);
    sm.push_back(x.sm);
    sampled.push_back(x.update_fluctuation);
  }
  r.coupling = mean_std(coupling);
  r.action_fluctuation = mean_std(fluctuation);
  r.return_mean = mean_std(ret);
  r.sm = mean_std(sm);
  r.update_fluctuation = mean_std(sampled);
}

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

// "45.12 ± 0.34"; a single seed's std as "–", a missing mean as "n/a".
std::string pm(const MeanStd& s, double scale, int decimals) {
  if (!std::isfinite(s.mean)) return "n/a";
  char buf[96];
  if (std::isfinite(s.std))
    std::snprintf(buf, sizeof buf, "%.*f ± %.*f", decimals, scale * s.mean, decimals, scale * s.std);
  else
    std::snprintf(buf, sizeof buf, "%.*f ± –", decimals, scale * s.mean);
  return buf;
}

std::string csv_number(double v) {
  if (!std::isfinite(v)) return "";
  char buf[40];
  const auto end = std::to_chars(buf, buf + sizeof buf, v).ptr;  // shortest text that reads back exactly
  return std::string(buf, end);
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

// Keys that do not change what a run computes: runs differing only in them are the same experiment.
const std::vector<std::string> kExecutionOnlyKeys = {"train.threads", "train.checkpoint_every_epochs"};

// The runs of one method split by configuration (every key but the seed, the output folder and the
// execution-only keys), in path order: runs of another length or learning rate never share a mean.
std::vector<std::vector<const Run*>> same_config_clusters(const std::vector<const Run*>& runs) {
  std::vector<std::vector<const Run*>> clusters;
  for (const Run* r : runs) {
    bool placed = false;
    for (auto& c : clusters)
      if (config_differences(c.front()->toml, r->toml, kExecutionOnlyKeys).empty()) {
        c.push_back(r), placed = true;
        break;
      }
    if (!placed) clusters.push_back({r});
  }
  return clusters;
}

// The keys in which the clusters' configurations differ, sorted.
std::vector<std::string> distinguishing_keys(const std::vector<std::vector<const Run*>>& clusters) {
  std::set<std::string> keys;
  for (size_t i = 1; i < clusters.size(); ++i)
    for (const auto& d : config_differences(clusters[0].front()->toml, clusters[i].front()->toml, kExecutionOnlyKeys))
      keys.insert(d.key);
  return {keys.begin(), keys.end()};
}

// "train.total_steps=100000, ppo.lr=1e-4" for a run's values of `keys` (the first four).
std::string key_values(const Run& r, const std::vector<std::string>& keys) {
  const auto values = config_values(r.toml);
  std::string s;
  for (size_t i = 0; i < keys.size() && i < 4; ++i) {
    const auto it = values.find(keys[i]);
    s += (i ? ", " : "") + keys[i] + "=" + (it == values.end() ? "(absent)" : it->second);
  }
  if (keys.size() > 4) s += ", …";
  return s;
}

std::string seeds_text(const std::vector<uint64_t>& seeds) {
  std::string s;
  for (size_t i = 0; i < seeds.size(); ++i) {
    if (i) s += ' ';
    s += std::to_string(seeds[i]);
  }
  return s;
}

}  // namespace

MeanStd mean_std(const std::vector<double>& v) {
  MeanStd s;
  if (v.empty()) return s;
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / double(v.size());
  if (v.size() > 1) {
    double ss = 0;
    for (double x : v) ss += (x - s.mean) * (x - s.mean);
    s.std = std::sqrt(ss / double(v.size() - 1));
  }
  return s;
}

// PPO+SAPPS, LipsNet-G, ...; off-policy runs: SAC, TD3+SAPPS, ...
std::string method_label(const std::string& kind, const std::string& algorithm) {
  if (algorithm == "imitation") return "student (BC + DAgger)";  // the oracle's detector-only student
  std::string base;
  for (char ch : algorithm) base += char(std::toupper(static_cast<unsigned char>(ch)));
  if (kind == "none") return base;
  if (kind == "sapps") return base + "+SAPPS";
  if (kind == "caps") return base + "+CAPS";
  if (kind == "lipsnet_g") return "LipsNet-G";
  if (kind == "lipsnet_l") return "LipsNet-L";
  return kind;
}

ReportTable build_report(const std::vector<std::string>& dirs, const ReportOptions& options,
                         const std::string& config_dir) {
  if (dirs.empty()) throw FileError("report: no folders given");
  if (!options.references.empty() && !options.evaluate)
    throw InputError("report: references asked for without an evaluator");

  // Run folders in path order, each once even when the given folders overlap.
  std::vector<fs::path> folders;
  for (const auto& d : dirs) {
    if (!fs::is_directory(d)) throw FileError(d + ": no such folder");
    find_run_folders(fs::path(d), folders);
  }
  std::set<fs::path> seen;
  std::vector<fs::path> unique;
  for (const auto& f : folders)
    if (seen.insert(fs::weakly_canonical(f)).second) unique.push_back(f);
  std::sort(unique.begin(), unique.end());

  ReportTable t;
  std::vector<Run> runs;
  for (const auto& f : unique) {
    const fs::path result = f / "result.json";
    if (!fs::exists(result)) {
      t.skipped.push_back(f.string());
      continue;
    }
    Run run;
    run.path = f.string();
    run.config = load_train_config((f / "config.toml").string(), {}, config_dir);
    run.toml = train_config_to_toml(run.config);
    read_result(result.string(), run);
    if (fs::is_regular_file(f.parent_path() / "pipeline.json")) run.variant = "pipeline " + f.filename().string();
    if (fs::is_regular_file(f.parent_path().parent_path() / "sweep.json"))
      run.variant = "sweep " + f.parent_path().filename().string();
    runs.push_back(std::move(run));
  }
  if (runs.empty()) {
    std::string where;
    for (const auto& d : dirs) where += (where.empty() ? "" : ", ") + d;
    throw FileError(where + ": no finished runs (a folder with config.toml and result.json); " +
                    std::to_string(t.skipped.size()) + " unfinished");
  }

  // Experiment → method → runs; the map orders experiments by (mode, velocity, r0).
  std::map<ExperimentKey, std::map<std::pair<size_t, std::string>, std::vector<const Run*>>> groups;
  for (const auto& r : runs) {
    const std::string& kind = r.config.regulariser.kind;
    groups[experiment_of(r.config, r.variant)][{method_rank(kind), kind}].push_back(&r);
  }

  for (const auto& [key, methods] : groups) {
    std::set<uint64_t> experiment_seeds;
    const Run* first = nullptr;  // the experiment's first run in path order: its config drives the references
    for (const auto& [method, members] : methods) {
      const std::vector<std::vector<const Run*>> clusters = same_config_clusters(members);
      const std::vector<std::string> keys = distinguishing_keys(clusters);
      if (clusters.size() > 1) {
        std::string w = experiment_label(key) + ", " + method_label(method.second, members.front()->config.train.algorithm) +
                        ": the runs differ in ";
        for (size_t i = 0; i < keys.size(); ++i) w += (i ? ", " : "") + keys[i];
        t.warnings.push_back(w + "; reported as " + std::to_string(clusters.size()) + " separate rows");
      }
      for (const auto& cluster : clusters) {
        ReportRow row = row_for(key);
        row.kind = method.second;
        row.method = method_label(row.kind, cluster.front()->config.train.algorithm);
        if (clusters.size() > 1) row.method += " [" + key_values(*cluster.front(), keys) + "]";
        row.n = int(cluster.size());
        std::vector<ReportMetrics> m;
        std::vector<double> wall;
        row.steps = cluster.front()->steps;
        std::map<uint64_t, std::vector<std::string>> by_seed;
        for (const Run* r : cluster) {
          m.push_back(r->metrics);
          wall.push_back(r->wall_s);
          row.seeds.push_back(r->seed);
          row.runs.push_back(r->path);
          row.steps = std::min(row.steps, r->steps);
          experiment_seeds.insert(r->seed);
          by_seed[r->seed].push_back(r->path);
          if (!first || r->path < first->path) first = r;
        }
        for (const auto& [seed, paths] : by_seed) {
          if (paths.size() < 2) continue;
          std::string w = row.experiment + ", " + row.method + ": seed " + std::to_string(seed) + " appears " +
                          std::to_string(paths.size()) + " times (";
          for (size_t i = 0; i < paths.size(); ++i) w += (i ? ", " : "") + paths[i];
          t.warnings.push_back(w + "); its mean counts that seed more than once");
          row.duplicate_seeds.push_back(seed);
        }
        aggregate(m, row);
        row.wall_s = mean_std(wall).mean;
        t.groups.push_back(std::move(row));
      }
    }
    // The same test screens for every method of a seed: each distinct seed once. The classical
    // controllers drive the AO env only: other envs' experiments get no reference rows.
    for (const auto& controller : options.references) {
      if (!task_config(first->config.env.kind).is_ao()) break;
      ReportRow row = row_for(key);
      row.kind = controller;
      row.method = reference_label(controller);
      row.reference = true;
      row.episodes = options.episodes > 0 ? options.episodes : first->config.eval.episodes;
      std::vector<ReportMetrics> m;
      for (uint64_t seed : experiment_seeds) {
        m.push_back(options.evaluate(first->config, seed, controller, options.episodes));
        row.seeds.push_back(seed);
      }
      row.n = int(m.size());
      aggregate(m, row);
      t.references.push_back(std::move(row));
    }
  }
  // Each method row relative to its experiment's Shack–Hartmann row.
  for (ReportRow& g : t.groups)
    for (const ReportRow& ref : t.references)
      if (ref.experiment == g.experiment && ref.kind == "shack-hartmann" && ref.coupling.mean > 0)
        g.of_shack_hartmann = {g.coupling.mean / ref.coupling.mean, g.coupling.std / ref.coupling.mean};
  return t;
}

void check_run_logs(const ReportTable& t) {
  for (const auto& row : t.groups)
    for (const auto& dir : row.runs) {
      const std::string file = dir + "/metrics.jsonl";
      std::ifstream in(file);
      if (!in) throw FileError(file + ": missing");
      std::string line;
      int previous = -1;
      for (int n = 1; std::getline(in, line); ++n) {
        const nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
        const auto where = file + ": line " + std::to_string(n);
        if (!j.is_object()) throw FileError(where + " is not a JSON object");
        if (!j.contains("epoch") || !j["epoch"].is_number_integer()) throw FileError(where + ": no integer 'epoch'");
        if (!j.contains("steps") || !j["steps"].is_number_integer()) throw FileError(where + ": no integer 'steps'");
        if (j["epoch"].get<int>() <= previous) throw FileError(where + ": epoch " + j["epoch"].dump() + " out of order");
        previous = j["epoch"].get<int>();
        // Numbers, nulls, and arrays of numbers (an imitation run's per-action records); the
        // curves read only the numbers.
        auto is_number = [](const nlohmann::json& x) { return x.is_number(); };
        for (const auto& [k, v] : j.items())
          if (!v.is_number() && !v.is_null() && !(v.is_array() && std::all_of(v.begin(), v.end(), is_number)))
            throw FileError(where + ": '" + k + "' is not a number (nor an array of numbers)");
      }
      if (previous < 0) throw FileError(file + ": no epoch records");
    }
}

std::string report_markdown(const ReportTable& t) {
  std::ostringstream s;
  // "% of SH": coupling relative to the experiment's Shack–Hartmann row; "fluctuation (sampled)":
  // the reference's measure of the training updates (R§6.1), Table 6.7's column.
  s << "| experiment | method | seeds | coupling % | % of SH | action fluctuation | fluctuation (sampled) | return | Sm | steps |\n"
    << "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  auto line = [&](const ReportRow& r) {
    s << "| " << r.experiment << " | " << r.method << " | " << r.n << " | " << pm(r.coupling, 100, 2) << " | "
      << (r.reference ? "–" : pm(r.of_shack_hartmann, 100, 1)) << " | " << pm(r.action_fluctuation, 1, 4) << " | "
      << (r.reference ? "–" : pm(r.update_fluctuation, 1, 3)) << " | " << pm(r.return_mean, 1, 3) << " | "
      << pm(r.sm, 1, 4) << " | " << (r.steps >= 0 ? std::to_string(r.steps) : "–") << " |\n";
  };
  // Each experiment's methods, then its references (both lists are in experiment order).
  size_t ref = 0;
  for (size_t i = 0; i < t.groups.size(); ++i) {
    line(t.groups[i]);
    const bool last_of_experiment = i + 1 == t.groups.size() || t.groups[i + 1].experiment != t.groups[i].experiment;
    if (last_of_experiment)
      for (; ref < t.references.size() && t.references[ref].experiment == t.groups[i].experiment; ++ref)
        line(t.references[ref]);
  }
  for (; ref < t.references.size(); ++ref) line(t.references[ref]);
  if (!t.skipped.empty()) s << "\nSkipped (no result.json): " << t.skipped.size() << " run folder(s)\n";
  if (!t.warnings.empty()) {
    s << "\nWarnings:\n";
    for (const auto& w : t.warnings) s << "- " << w << "\n";
  }
  return s.str();
}

std::string report_csv(const ReportTable& t) {
  std::ostringstream s;
  s << "experiment,mode,velocity,r0,method,kind,reference,n,seeds,coupling_mean,coupling_std,"
       "action_fluctuation_mean,action_fluctuation_std,return_mean,return_std,sm_mean,sm_std,steps,wall_s_mean,"
       "of_shack_hartmann_mean,of_shack_hartmann_std,update_fluctuation_mean,update_fluctuation_std\n";
  auto line = [&](const ReportRow& r) {
    s << csv_field(r.experiment) << ',' << csv_field(r.mode) << ',' << csv_number(r.velocity) << ','
      << csv_number(r.r0) << ',' << csv_field(r.method) << ',' << csv_field(r.kind) << ','
      << (r.reference ? "true" : "false") << ',' << r.n << ',' << seeds_text(r.seeds) << ','
      << csv_number(r.coupling.mean) << ',' << csv_number(r.coupling.std) << ','
      << csv_number(r.action_fluctuation.mean) << ',' << csv_number(r.action_fluctuation.std) << ','
      << csv_number(r.return_mean.mean) << ',' << csv_number(r.return_mean.std) << ',' << csv_number(r.sm.mean)
      << ',' << csv_number(r.sm.std) << ',' << (r.steps >= 0 ? std::to_string(r.steps) : "") << ','
      << csv_number(r.wall_s) << ',' << csv_number(r.of_shack_hartmann.mean) << ',' << csv_number(r.of_shack_hartmann.std)
      << ',' << csv_number(r.update_fluctuation.mean) << ',' << csv_number(r.update_fluctuation.std) << '\n';
  };
  for (const auto& r : t.groups) line(r);
  for (const auto& r : t.references) line(r);
  return s.str();
}

nlohmann::json report_json(const ReportTable& t) {
  auto row_json = [](const ReportRow& r) {
    nlohmann::json j = {{"experiment", r.experiment},
                        {"mode", r.mode},
                        {"velocity", r.velocity},
                        {"r0", r.r0},
                        {"method", r.method},
                        {r.reference ? "controller" : "kind", r.kind},
                        {"n", r.n},
                        {"seeds", r.seeds},
                        {"runs", r.runs},
                        {"coupling_mean", num(r.coupling.mean)},
                        {"coupling_std", num(r.coupling.std)},
                        {"action_fluctuation_mean", num(r.action_fluctuation.mean)},
                        {"action_fluctuation_std", num(r.action_fluctuation.std)},
                        {"return_mean", num(r.return_mean.mean)},
                        {"return_std", num(r.return_mean.std)},
                        {"sm_mean", num(r.sm.mean)},
                        {"sm_std", num(r.sm.std)}};
    if (!r.reference) {
      j["of_shack_hartmann_mean"] = num(r.of_shack_hartmann.mean);
      j["of_shack_hartmann_std"] = num(r.of_shack_hartmann.std);
      j["update_fluctuation_mean"] = num(r.update_fluctuation.mean);
      j["update_fluctuation_std"] = num(r.update_fluctuation.std);
    }
    if (r.reference) {
      j["episodes"] = r.episodes;
    } else {
      j["duplicate_seeds"] = r.duplicate_seeds;
      j["steps"] = r.steps;
      j["wall_s_mean"] = num(r.wall_s);
    }
    return j;
  };
  nlohmann::json groups = nlohmann::json::array(), references = nlohmann::json::array();
  for (const auto& r : t.groups) groups.push_back(row_json(r));
  for (const auto& r : t.references) references.push_back(row_json(r));
  return {{"groups", groups}, {"references", references}, {"skipped", t.skipped}, {"warnings", t.warnings}};
}

}  // namespace sapps
