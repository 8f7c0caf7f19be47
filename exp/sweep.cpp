#include "exp/sweep.hpp"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <cerrno>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "exp/run_folder.hpp"
#include "exp/train_config_io.hpp"

namespace sapps {

namespace fs = std::filesystem;

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string part;
  std::stringstream ss(s);
  while (std::getline(ss, part, sep)) out.push_back(part);
  if (!s.empty() && s.back() == sep) out.push_back("");
  return out;
}

// A folder name from "key=value": letters, digits and . _ - = stay, anything else becomes '_'.
std::string folder_part(const std::string& s) {
  std::string out;
  for (char ch : s) out += (std::isalnum(static_cast<unsigned char>(ch)) || ch == '.' || ch == '_' || ch == '-' || ch == '=') ? ch : '_';
  return out;
}

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char ch : s) out += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return out + "'";
}

std::vector<std::string> train_args(const SweepSpec& spec, const SweepRun& r, bool resume) {
  std::vector<std::string> a = {"train", "--config", spec.config, "--seed", std::to_string(r.seed), "--out", r.dir};
  for (const auto& s : r.sets) a.push_back("--set"), a.push_back(s);
  if (resume) a.push_back("--resume");
  return a;
}

pid_t start(const std::string& binary, const std::vector<std::string>& args, const std::string& log) {
  std::vector<std::string> argv = {binary};
  argv.insert(argv.end(), args.begin(), args.end());
  const pid_t pid = ::fork();
  if (pid < 0) throw Error("sweep: fork failed");
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0) ::dup2(fd, 1), ::dup2(fd, 2);
    std::vector<char*> c;
    for (auto& s : argv) c.push_back(s.data());
    c.push_back(nullptr);
    ::execv(binary.c_str(), c.data());
    ::_exit(127);
  }
  return pid;
}

}  // namespace

std::vector<uint64_t> parse_seeds(const std::string& text) {
  std::vector<uint64_t> seeds;
  for (const std::string& part : split(text, ',')) {
    const auto dash = part.find('-');
    try {
      size_t used = 0;
      if (dash == std::string::npos) {
        seeds.push_back(std::stoull(part, &used));
        if (used != part.size()) throw std::invalid_argument("");
      } else {
        const uint64_t a = std::stoull(part.substr(0, dash), &used);
        if (used != dash) throw std::invalid_argument("");
        const std::string rest = part.substr(dash + 1);
        const uint64_t b = std::stoull(rest, &used);
        if (used != rest.size() || b < a || b - a > 100000) throw std::invalid_argument("");
        for (uint64_t s = a; s <= b; ++s) seeds.push_back(s);
      }
    } catch (const std::exception&) {
      throw ConfigError("--seeds", "expected seeds like 0-9, 0,3,5 or 1-3,7; got \"" + text + "\"");
    }
  }
  if (seeds.empty()) throw ConfigError("--seeds", "no seeds");
  return seeds;
}

std::vector<SweepRun> expand_sweep(const SweepSpec& spec, const std::string& config_dir) {
  // Grid: key → values, in the order given.
  std::vector<std::pair<std::string, std::vector<std::string>>> grid;
  for (const std::string& g : spec.grid) {
    const auto eq = g.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == g.size())
      throw ConfigError("--set-grid", "expected key=v1,v2,...; got \"" + g + "\"");
    grid.push_back({g.substr(0, eq), split(g.substr(eq + 1), ',')});
    for (const auto& v : grid.back().second)
      if (v.empty()) throw ConfigError(grid.back().first, "an empty value in --set-grid \"" + g + "\"");
    for (size_t k = 0; k + 1 < grid.size(); ++k)
      if (grid[k].first == grid.back().first) throw ConfigError(grid.back().first, "named twice in --set-grid");
  }
  // The cartesian product, first key slowest.
  std::vector<std::vector<std::string>> combos = {{}};
  for (const auto& [key, values] : grid) {
    std::vector<std::vector<std::string>> next;
    for (const auto& c : combos)
      for (const auto& v : values) {
        auto n = c;
        n.push_back(key + "=" + v);
        next.push_back(n);
      }
    combos = next;
  }
  std::vector<SweepRun> runs;
  for (const auto& combo : combos) {
    std::string name;
    for (const auto& kv : combo) name += (name.empty() ? "" : ",") + folder_part(kv);
    if (name.empty()) name = "base";
    std::vector<std::string> sets = spec.sets;
    sets.insert(sets.end(), combo.begin(), combo.end());
    load_train_config(spec.config, sets, config_dir);  // checks every key and value before anything runs
    for (uint64_t seed : spec.seeds) {
      SweepRun r;
      r.index = int(runs.size());
      r.seed = seed;
      r.dir = (fs::path(spec.out_dir) / name / ("s" + std::to_string(seed))).string();
      r.sets = sets;
      runs.push_back(r);
    }
  }
  return runs;
}

std::vector<SweepRun> write_sweep(const SweepSpec& spec, const std::string& config_dir) {
  const std::vector<SweepRun> runs = expand_sweep(spec, config_dir);
  create_output_folder(spec.out_dir, "--out");
  nlohmann::json j = {{"config", spec.config}, {"sets", spec.sets}, {"grid", spec.grid}, {"seeds", spec.seeds}};
  for (const SweepRun& r : runs) j["runs"].push_back({{"index", r.index}, {"seed", r.seed}, {"dir", r.dir}, {"sets", r.sets}});
  write_file_atomically((fs::path(spec.out_dir) / "sweep.json").string(), j.dump(2) + "\n");
  return runs;
}

nlohmann::json run_sweep_locally(const SweepSpec& spec, const std::vector<SweepRun>& runs, int jobs,
                                 const std::string& binary) {
  if (jobs < 1 || jobs > 256) throw ConfigError("-j", "must be in [1, 256], got " + std::to_string(jobs));
  std::vector<const SweepRun*> todo;
  int finished_before = 0;
  for (const SweepRun& r : runs) {
    if (fs::is_regular_file(r.dir + "/result.json")) {
      ++finished_before;
    } else {
      todo.push_back(&r);
    }
  }
  std::map<pid_t, const SweepRun*> running;
  nlohmann::json failed = nlohmann::json::array();
  int ran = 0;
  size_t next = 0;
  while (next < todo.size() || !running.empty()) {
    while (next < todo.size() && int(running.size()) < jobs) {
      const SweepRun& r = *todo[next++];
      fs::create_directories(fs::path(r.dir).parent_path());
      const bool resume = fs::is_regular_file(r.dir + "/checkpoint.pt");
      running[start(binary, train_args(spec, r, resume), r.dir + ".log")] = &r;
    }
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      break;
    }
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    ++ran;
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) failed.push_back(it->second->dir);
    running.erase(it);
  }
  return {{"runs", runs.size()}, {"finished_before", finished_before}, {"ran", ran}, {"failed", failed},
          {"out", spec.out_dir}};
}

std::string write_slurm_script(const SweepSpec& spec, const std::vector<SweepRun>& runs, const std::string& binary,
                               int cpus_per_task, const std::string& time_limit, const std::string& partition) {
  if (cpus_per_task < 1 || cpus_per_task > 1024) throw ConfigError("--cpus-per-task", "must be in [1, 1024]");
  const std::string out = fs::absolute(spec.out_dir).string();
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# sapps sweep: " << runs.size() << " runs of " << spec.config << ", one per array task (sweep.json lists them).\n"
    << "# Submit: sbatch " << shell_quote(out + "/sweep.sbatch") << "   Aggregate: sapps report " << shell_quote(out) << "\n"
    << "#SBATCH --job-name=sapps-sweep\n"
    << "#SBATCH --array=0-" << runs.size() - 1 << "\n"
    << "#SBATCH --cpus-per-task=" << cpus_per_task << "\n"
    << "#SBATCH --output=" << out << "/slurm-%A_%a.out\n";
  if (!time_limit.empty()) s << "#SBATCH --time=" << time_limit << "\n";
  if (!partition.empty()) s << "#SBATCH --partition=" << partition << "\n";
  s << "set -euo pipefail\n"
    << "task=${SLURM_ARRAY_TASK_ID:?run this through sbatch, or set SLURM_ARRAY_TASK_ID}\n"
    << "sapps=" << shell_quote(fs::absolute(binary).string()) << "\n"
    << "case \"$task\" in\n";
  for (const SweepRun& r : runs) {
    SweepRun abs = r;
    abs.dir = fs::absolute(r.dir).string();
    s << "  " << r.index << ") out=" << shell_quote(abs.dir) << "; args=(";
    const auto a = train_args(spec, abs, false);
    for (size_t k = 0; k < a.size(); ++k) s << (k ? " " : "") << shell_quote(a[k]);
    s << ") ;;\n";
  }
  s << "  *) echo \"task $task: this sweep has tasks 0-" << runs.size() - 1 << "\" >&2; exit 2 ;;\n"
    << "esac\n"
    << "if [ -f \"$out/result.json\" ]; then echo \"done already: $out\"; exit 0; fi\n"
    << "mkdir -p \"$(dirname \"$out\")\"\n"
    << "if [ -f \"$out/checkpoint.pt\" ]; then args+=(--resume); fi\n"
    << "exec \"$sapps\" \"${args[@]}\"\n";
  const std::string path = out + "/sweep.sbatch";
  write_file_atomically(path, s.str());
  fs::permissions(path, fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec, fs::perm_options::add);
  return path;
}

}  // namespace sapps
