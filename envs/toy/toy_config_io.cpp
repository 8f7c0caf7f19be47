#include "envs/toy/toy_config_io.hpp"

#include "core/error.hpp"
#include "core/file_probe.hpp"
#include "core/preset_file.hpp"

namespace sapps {
namespace {

using namespace limits;

#define KEY(member, ...) \
  config_key<ToyConfig>("toy." #member, [](ToyConfig& c) -> auto& { return c.member; }, __VA_ARGS__)

std::vector<ConfigKey<ToyConfig>> toy_keys() {
  return {
      KEY(seed, closed(0, 9e18), "", "base seed; env i draws from random stream i; a training run replaces it by its --seed"),
      KEY(dims, closed(1, 64), "", "dimensions of position, velocity, target and force"),
      KEY(max_steps, closed(1, 1'000'000), "", "steps per episode (truncation)"),
      KEY(dt, open_closed(0, 10), "", "s per step"),
      KEY(damping, closed(0, 1), "", "v <- damping·v + dt·force"),
      KEY(target_range, open_closed(0, 1e6), "", "targets and starting points uniform in [−range, range]^dims"),
      KEY(control_cost, closed(0, 1e6), "", "reward = −‖p − target‖ − control_cost·‖a‖²"),
  };
}

#undef KEY

}  // namespace

const ConfigRegistry<ToyConfig>& toy_config_registry() {
  static const ConfigRegistry<ToyConfig> registry(toy_keys());
  return registry;
}

ToyConfig load_toy_config(const std::string& name_or_file, const std::vector<std::string>& overrides,
                          const std::string& config_dir) {
  ToyConfig c;
  if (!name_or_file.empty()) {
    const std::string file = preset_file(name_or_file, config_dir);
    if (!names_regular_file(file))
      throw ConfigError(name_or_file, "no such toy preset or file (the presets are configs/toy/*.toml without [train])");
    toy_config_registry().apply_file(c, file);
  }
  for (const std::string& o : overrides) toy_config_registry().apply_override(c, o);
  toy_config_registry().check_ranges(c);
  return c;
}

std::string toy_config_to_toml(const ToyConfig& c) {
  return "# Toy reach configuration, every key (written by sapps::toy_config_to_toml).\n" + toy_config_registry().to_toml(c);
}

}  // namespace sapps
