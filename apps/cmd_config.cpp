// sapps config: the resolved training configuration (preset + files + --set, every key of every
// section) as one JSON object, so that a user sees exactly what a preset means before running it.
#include <toml++/toml.h>

#include <memory>
#include <sstream>

#include "apps/cli.hpp"
#include "core/error.hpp"
#include "exp/train_config_io.hpp"

namespace sapps::cli {

namespace {

// A TOML table of sections (what train_config_to_toml writes) as JSON with the same types.
nlohmann::json table_json(const toml::table& t) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [key, node] : t) {
    const std::string k(key.str());
    if (const auto* sub = node.as_table()) j[k] = table_json(*sub);
    else if (const auto* b = node.as_boolean()) j[k] = b->get();
    else if (const auto* i = node.as_integer()) j[k] = i->get();
    else if (const auto* f = node.as_floating_point()) j[k] = f->get();
    else if (const auto* s = node.as_string()) j[k] = s->get();
    else throw Error("sapps config: unexpected TOML value at " + k);
  }
  return j;
}

}  // namespace

void add_config_commands(CLI::App& app) {
  struct ConfigOptions {
    std::string config = "ao/v50/sapps";
    std::vector<std::string> sets;
  };
  auto o = std::make_shared<ConfigOptions>();
  auto* cmd = app.add_subcommand("config", "print a training config as resolved (preset, files and --set), every key, as JSON");
  cmd->add_option("--config", o->config, "training preset (e.g. ao/v50/sapps) or a .toml file")->capture_default_str();
  cmd->add_option("--set", o->sets, "override a key: section.name=value (repeatable)");
  cmd->callback([o] {
    const std::string text = train_config_to_toml(load_train_config(o->config, o->sets, config_dir()));
    nlohmann::json j = table_json(toml::parse(text));
    j["config"] = o->config;  // not a TOML section: every section is a table
    print_json(j);
  });
}

}  // namespace sapps::cli
