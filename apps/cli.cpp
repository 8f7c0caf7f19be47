#include "apps/cli.hpp"

#include <unistd.h>

#include <cctype>
#include <climits>
#include <cstdlib>
#include <iostream>

#include "core/error.hpp"
#include "envs/ao/ao_config_io.hpp"
#include "exp/task_config.hpp"
#include "exp/train_config_io.hpp"

namespace sapps::cli {

std::string this_binary() {
  char buf[PATH_MAX];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) throw sapps::Error("cannot find the sapps binary (/proc/self/exe)");
  return std::string(buf, size_t(n));
}

std::string config_dir() {
  if (const char* dir = std::getenv("SAPPS_CONFIG_DIR")) return dir;
  return SAPPS_CONFIG_DIR;
}

void add_config_options(CLI::App* app, ConfigOptions& options, const std::string& also) {
  app->add_option("--config", options.config,
                  "an AO env preset (configs/NAME.toml, e.g. thesis) or an AO training preset whose env it takes "
                  "(e.g. ao/v50/sapps), or a .toml file of either" + also)
      ->capture_default_str();
  app->add_option("--set", options.sets, "override a key: --set section.key=value (repeatable)");
}

AoConfig load_config(const ConfigOptions& options) {
  if (!names_training_config(options.config, config_dir()))
    return load_ao_config(options.config, options.sets, config_dir());
  const TrainConfig t = load_train_config(options.config, options.sets, config_dir());
  if (!task_config(t.env.kind).is_ao())
    throw ConfigError(options.config, "a training config of env.kind " + t.env.kind + "; this command takes an AO env");
  return t.ao;
}

std::unique_ptr<AoEnv> make_reset_env(const AoConfig& config) {
  auto env = AoEnv::create(std::make_shared<const AoSystem>(config), 0, uint64_t(config.sim.seed));
  std::vector<double> obs;
  Info info;
  env->reset(uint64_t(config.sim.seed), obs, info);
  return env;
}

void print_json(const nlohmann::json& j) { std::cout << j.dump() << std::endl; }

nlohmann::json usage_error_json(const CLI::ParseError& e) {
  const std::string message = e.what();
  nlohmann::json j = {{"error", message.empty() ? e.get_name() : message}, {"kind", e.get_name()}};
  // CLI11 starts most messages with the option: "--seed: Value abc could not be converted".
  const size_t dash = message.find("--");
  if (dash != std::string::npos) {
    size_t end = dash + 2;
    while (end < message.size() && (std::isalnum(static_cast<unsigned char>(message[end])) || message[end] == '-' || message[end] == '_')) ++end;
    if (end > dash + 2) j["key"] = message.substr(dash, end - dash);
  }
  return j;
}

}  // namespace sapps::cli
