#include "exp/pipeline.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <ostream>

#include <toml++/toml.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "exp/run_folder.hpp"
#include "exp/task_config.hpp"
#include "exp/train_config_io.hpp"
#include "exp/train_run.hpp"

namespace sapps {

namespace fs = std::filesystem;

namespace {

std::string at(const std::string& file, const toml::source_region& r) {
  return " (" + file + ", line " + std::to_string(r.begin.line) + ")";
}

bool good_name(const std::string& n) {
  return !n.empty() && std::all_of(n.begin(), n.end(), [](char ch) {
    return (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') || ch == '_';
  });
}

std::string stage_dir(const std::string& out_dir, size_t k, const PipelineStage& s) {
  return (fs::path(out_dir) / (std::to_string(k + 1) + "_" + s.name)).string();
}

nlohmann::json read_json_file(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

// A stage on a plant that did not finish: its folder is kept beside, and the stage starts again.
void set_aside(const std::string& dir, std::ostream& progress) {
  for (int n = 1;; ++n) {
    const std::string kept = dir + ".failed-" + std::to_string(n);
    if (fs::exists(kept)) continue;
    fs::rename(dir, kept);
    progress << "pipeline: the unfinished plant stage " << dir << " is kept as " << kept << "; starting it again\n";
    return;
  }
}

}  // namespace

std::vector<std::string> pipeline_presets(const std::string& config_dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(fs::path(config_dir) / "pipeline", ec))
    if (e.path().extension() == ".toml") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

Pipeline load_pipeline(const std::string& name_or_file, const std::string& config_dir) {
  Pipeline p;
  const bool is_path = name_or_file.size() > 5 && name_or_file.ends_with(".toml");
  p.file = is_path ? name_or_file : (fs::path(config_dir) / "pipeline" / (name_or_file + ".toml")).string();
  if (!fs::is_regular_file(p.file)) {
    std::string list;
    for (const auto& n : pipeline_presets(config_dir)) list += (list.empty() ? "" : ", ") + n;
    throw ConfigError(name_or_file, is_path ? "no such pipeline file"
                                            : "unknown pipeline; available: " + (list.empty() ? "(none)" : list) +
                                                  " (the .toml files of " + config_dir + "/pipeline)");
  }
  toml::table root;
  try {
    root = toml::parse_file(p.file);
  } catch (const toml::parse_error& e) {
    throw ConfigError(p.file, "malformed TOML at line " + std::to_string(e.source().begin.line) + ": " +
                                  std::string(e.description()));
  }
  for (const auto& [key, node] : root) {
    const std::string k(key.str());
    if (k != "pipeline" && k != "stage")
      throw ConfigError(k, "unknown section; a pipeline file has [pipeline] and [[stage]] tables" + at(p.file, key.source()));
  }
  const toml::table* head = root["pipeline"].as_table();
  if (!head) throw ConfigError("pipeline.base", "missing: a pipeline file needs [pipeline] with base = \"<training config>\" (" + p.file + ")");
  for (const auto& [key, node] : *head) {
    const std::string k(key.str());
    if (k != "base") throw ConfigError("pipeline." + k, "unknown key; [pipeline] has base only" + at(p.file, key.source()));
  }
  const auto base = (*head)["base"].value<std::string>();
  if (!base || base->empty()) throw ConfigError("pipeline.base", "must be a training config name or .toml file (" + p.file + ")");
  p.base = *base;

  const toml::array* stages = root["stage"].as_array();
  if (!stages || stages->empty()) throw ConfigError("stage", "a pipeline needs at least one [[stage]] (" + p.file + ")");
  for (size_t i = 0; i < stages->size(); ++i) {
    const std::string where = "stage[" + std::to_string(i + 1) + "]";
    const toml::table* t = stages->get(i)->as_table();
    if (!t) throw ConfigError(where, "must be a [[stage]] table (" + p.file + ")");
    PipelineStage s;
    for (const auto& [key, node] : *t) {
      const std::string k(key.str());
      if (k == "name") {
        if (!node.is_string()) throw ConfigError(where + ".name", "expected a string" + at(p.file, node.source()));
        s.name = *node.value<std::string>();
      } else if (k == "set") {
        const toml::array* a = node.as_array();
        if (!a) throw ConfigError(where + ".set", "expected an array of \"section.name=value\" strings" + at(p.file, node.source()));
        for (const auto& e : *a) {
          const auto v = e.value<std::string>();
          if (!v || v->find('=') == std::string::npos)
            throw ConfigError(where + ".set", "expected \"section.name=value\" strings" + at(p.file, e.source()));
          s.sets.push_back(*v);
        }
      } else {
        throw ConfigError(where + "." + k, "unknown key; a [[stage]] has name and set" + at(p.file, key.source()));
      }
    }
    if (!good_name(s.name)) throw ConfigError(where + ".name", "must be letters a-z, digits and _, got \"" + s.name + "\" (" + p.file + ")");
    for (const auto& other : p.stages)
      if (other.name == s.name) throw ConfigError(where + ".name", "\"" + s.name + "\" names two stages (" + p.file + ")");
    p.stages.push_back(s);
  }
  return p;
}

nlohmann::json run_pipeline(const Pipeline& p, const std::string& base_override, const std::vector<std::string>& sets,
                            uint64_t seed, const std::string& out_dir, const std::string& config_dir,
                            std::ostream& progress, bool tty) {
  const std::string base = base_override.empty() ? p.base : base_override;
  // Every stage's config first: a typo in the last stage must not cost the first one's hours.
  std::vector<TrainConfig> configs;
  for (const PipelineStage& s : p.stages) {
    std::vector<std::string> all = s.sets;
    all.insert(all.end(), sets.begin(), sets.end());
    try {
      configs.push_back(load_train_config(base, all, config_dir));
    } catch (const ConfigError& e) {
      std::string message = e.what();
      const size_t cut = message.find("': ");
      if (cut != std::string::npos) message = message.substr(cut + 3);
      throw ConfigError(e.key(), message + " (pipeline stage " + s.name + ")");
    }
    if (configs.back().train.algorithm != "ppo")
      throw ConfigError("train.algorithm", "pipeline stages hand over PPO's state: must be ppo, got " +
                                               configs.back().train.algorithm + " (stage " + s.name + ")");
  }
  create_output_folder(out_dir, "--out");

  nlohmann::json summary = {{"pipeline", p.file}, {"base", base}, {"seed", seed}, {"stages", nlohmann::json::array()}};
  std::string csv = "stage,stage_name,env_kind,global_steps,steps,epoch,train_return,test_return,test_action_fluctuation,test_sm\n";
  int64_t offset = 0;
  std::string previous;  // the last stage's checkpoint
  for (size_t k = 0; k < p.stages.size(); ++k) {
    const PipelineStage& s = p.stages[k];
    const TrainConfig& c = configs[k];
    const std::string dir = stage_dir(out_dir, k, s);
    const uint64_t stage_seed = seed + k;
    nlohmann::json result;
    if (fs::is_regular_file(dir + "/result.json")) {
      progress << "pipeline: stage " << k + 1 << " (" << s.name << ") is done, skipped\n";
      result = read_json_file(dir + "/result.json");
    } else {
      bool resume = fs::is_regular_file(dir + "/checkpoint.pt");
      if (resume && !task_config(c.env.kind).replayable()) set_aside(dir, progress), resume = false;
      progress << "pipeline: stage " << k + 1 << " (" << s.name << ", env.kind = " << c.env.kind << ")"
               << (previous.empty() ? "" : " from " + previous) << (resume ? ", resumed" : "") << "\n";
      result = run_training(c, stage_seed, dir, resume, progress, tty, previous);
    }
    // This stage's epochs on the pipeline's axis of env steps.
    std::ifstream in(dir + "/metrics.jsonl");
    std::string line;
    int64_t last_steps = 0;
    auto cell = [](const nlohmann::json& j, const char* key) {
      return j.contains(key) && j[key].is_number() ? j[key].dump() : std::string();
    };
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      const auto j = nlohmann::json::parse(line);
      last_steps = j.value("steps", int64_t(0));
      csv += std::to_string(k + 1) + "," + s.name + "," + c.env.kind + "," + std::to_string(offset + last_steps) + "," +
             std::to_string(last_steps) + "," + std::to_string(j.value("epoch", 0)) + "," + cell(j, "train_return") +
             "," + cell(j, "test_return") + "," + cell(j, "test_action_fluctuation") + "," + cell(j, "test_sm") + "\n";
    }
    nlohmann::json stage = {{"stage", k + 1},
                            {"name", s.name},
                            {"dir", dir},
                            {"env_kind", c.env.kind},
                            {"seed", stage_seed},
                            {"init_from", previous.empty() ? nlohmann::json(nullptr) : nlohmann::json(previous)},
                            {"first_global_step", offset}};
    for (const char* key : {"steps", "test_return", "test_action_fluctuation", "test_sm", "test_coupling_mean"})
      stage[key] = result.value(key, nlohmann::json(nullptr));
    summary["stages"].push_back(stage);
    offset += last_steps;
    previous = dir + "/checkpoint.pt";
  }
  summary["steps"] = offset;
  write_file_atomically(out_dir + "/pipeline_metrics.csv", csv);
  write_file_atomically(out_dir + "/pipeline.json", summary.dump(2) + "\n");
  return summary;
}

}  // namespace sapps
