// env.kind = ao, its training sections: the AO env's (an AO preset, env.preset, and its keys).
#include "core/error.hpp"
#include "core/file_probe.hpp"
#include "core/preset_file.hpp"
#include "envs/ao/ao_config_io.hpp"
#include "exp/task_config.hpp"

namespace sapps {
namespace {

// The rule of core/preset_file.hpp, as load_ao_config applies it (a missing path is its error).
void require_ao_preset(const std::string& preset, const std::string& config_dir) {
  if (is_config_path(preset) || names_regular_file(preset_file(preset, config_dir))) return;
  std::string list;
  for (const std::string& p : ao_config_presets(config_dir)) list += (list.empty() ? "" : ", ") + p;
  throw ConfigError("env.preset", "unknown AO preset " + config_detail::toml_quote(preset) + "; available presets: " +
                                      (list.empty() ? "(none)" : list) + " (the .toml files in " + config_dir + ")");
}

class AoTaskConfig : public TaskConfig {
 public:
  std::string kind() const override { return "ao"; }
  std::string doc() const override { return "the WSL-AO env, frame-stacked (the AO sections of the file)"; }
  void add_keys(ConfigRegistry<TrainConfig>& r) const override {
    r.add_nested(ao_config_registry(), [](TrainConfig& c) -> AoConfig& { return c.ao; });
  }
  void start(const TrainConfig& first, TrainConfig& c, const std::string& config_dir) const override {
    require_ao_preset(first.env.preset, config_dir);
    c.ao = load_ao_config(first.env.preset, {}, config_dir);
  }
  void validate(const TrainConfig& c) const override { validate_ao_config(c.ao); }
  std::string to_toml(const TrainConfig& c) const override { return ao_config_to_toml(c.ao); }
  bool is_ao() const override { return true; }
  int stack(const TrainConfig& c) const override { return c.env.stack; }
  int frame_obs_dim(const TrainConfig& c) const override { return c.ao.detector.pixels * c.ao.detector.pixels; }
  Experiment experiment(const TrainConfig& c) const override {
    return {c.ao.atmosphere.mode, c.ao.atmosphere.velocity, c.ao.atmosphere.r0};
  }
};

}  // namespace

const TaskConfig& ao_task_config() {
  static const AoTaskConfig config;
  return config;
}

}  // namespace sapps
