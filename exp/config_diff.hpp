#pragma once
// Key-by-key comparison of two configurations in the TOML text that train_config_to_toml writes
// ("[section]" lines, then "name = value" lines). Used where two configurations must be the same and
// the user needs to know which key is not: a refused --resume, a report group that mixes runs.
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace sapps {

// "section.name" → the value's text as written.
std::map<std::string, std::string> config_values(const std::string& toml);

struct ConfigDifference {
  std::string key;
  std::string a, b;  // the values in the first and second text; "(absent)" where a key is missing
};

// Every key whose value differs, in key order; keys in `ignored` are skipped.
std::vector<ConfigDifference> config_differences(const std::string& a, const std::string& b,
                                                 const std::vector<std::string>& ignored = {});

// The first of those, or nothing when the two are the same.
std::optional<ConfigDifference> first_config_difference(const std::string& a, const std::string& b);

}  // namespace sapps
