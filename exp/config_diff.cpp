#include "exp/config_diff.hpp"

#include <algorithm>
#include <set>
#include <sstream>

namespace sapps {

namespace {
std::string trimmed(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r"), b = s.find_last_not_of(" \t\r");
  return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}
}  // namespace

std::map<std::string, std::string> config_values(const std::string& toml) {
  std::map<std::string, std::string> out;
  std::istringstream in(toml);
  std::string line, section;
  while (std::getline(in, line)) {
    const std::string t = trimmed(line);
    if (t.empty() || t[0] == '#') continue;
    if (t.front() == '[' && t.back() == ']') {
      section = t.substr(1, t.size() - 2);
      continue;
    }
    const size_t eq = t.find('=');
    if (eq == std::string::npos) continue;
    out[section + "." + trimmed(t.substr(0, eq))] = trimmed(t.substr(eq + 1));
  }
  return out;
}

std::vector<ConfigDifference> config_differences(const std::string& a, const std::string& b,
                                                 const std::vector<std::string>& ignored) {
  const auto va = config_values(a), vb = config_values(b);
  std::set<std::string> keys;
  for (const auto& [k, v] : va) keys.insert(k);
  for (const auto& [k, v] : vb) keys.insert(k);
  std::vector<ConfigDifference> out;
  for (const auto& k : keys) {
    if (std::find(ignored.begin(), ignored.end(), k) != ignored.end()) continue;
    const auto ia = va.find(k), ib = vb.find(k);
    const std::string x = ia == va.end() ? "(absent)" : ia->second, y = ib == vb.end() ? "(absent)" : ib->second;
    if (x != y) out.push_back({k, x, y});
  }
  return out;
}

std::optional<ConfigDifference> first_config_difference(const std::string& a, const std::string& b) {
  const auto d = config_differences(a, b);
  if (d.empty()) return std::nullopt;
  return d.front();
}

}  // namespace sapps
