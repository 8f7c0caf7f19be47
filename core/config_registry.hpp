#pragma once
// One registry of configuration keys drives reading, checking, writing and documenting a config
// struct: each key has a name "section.name", an accessor to its member (whose C++ type decides the
// key's type), an allowed range or set of choices, and a one-line doc. Loading TOML files, `--set`
// overrides, range checks, TOML output, docs/*.md tables and the "did you mean" suggestions are all
// written once, here, for every config type (the AO env, training runs, MuJoCo, the quadcopter).
//
// Errors are ConfigError naming the key: unknown keys (with the closest known key suggested), wrong
// types, values out of range, unknown enum values, malformed overrides and malformed TOML (key = the
// file, with line and column).
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

namespace sapps {

// A value read from a file or an override, before it is checked against its key.
using ConfigValue = std::variant<bool, long long, double, std::string>;

// Allowed numeric range of a key: lo .. hi, each end open or closed; optionally even integers only.
struct ConfigLimits {
  double lo = -std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
  bool lo_open = false, hi_open = false;
  bool even = false;
  bool infinite_ok = false;  // ±inf allowed (bounds that may be open-ended: "inf" in TOML)
};

namespace limits {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr ConfigLimits any_value() { return {}; }
constexpr ConfigLimits greater_than(double lo) { return {lo, kInf, true, false, false}; }
constexpr ConfigLimits at_least(double lo) { return {lo, kInf, false, false, false}; }
constexpr ConfigLimits closed(double lo, double hi) { return {lo, hi, false, false, false}; }
constexpr ConfigLimits open_closed(double lo, double hi) { return {lo, hi, true, false, false}; }
constexpr ConfigLimits open(double lo, double hi) { return {lo, hi, true, true, false}; }
constexpr ConfigLimits even_in(double lo, double hi) { return {lo, hi, false, false, true}; }
constexpr ConfigLimits any_or_infinite() { return {-kInf, kInf, false, false, false, true}; }
}  // namespace limits

enum class ConfigKind { boolean, integer, real, choice, text };

// What a key is, independent of the struct it lives in.
struct ConfigKeyInfo {
  std::string name;     // "section.name"
  ConfigKind kind = ConfigKind::text;
  ConfigLimits limits;  // integer and real keys; every integer key has finite limits that fit its type
  std::string choices;  // choice keys: "a|b|c"
  std::string doc;      // one line
};

// ---- the struct-independent machinery (core/config_registry.cpp) ----
namespace config_detail {
std::string format_number(double v);  // shortest round-trip text: 1e-4, 0.1, 240
std::string format_real(double v);    // a TOML float literal: 10.0, 1e-4
std::string toml_quote(const std::string& s);
std::string value_text(const ConfigValue& v, bool quote_strings);
std::string describe_allowed(const ConfigKeyInfo& k);  // "> 0", "in [16, 2048] and even", "one of a|b"
// Type, range and choice check; an integer is accepted for a real key (returned as a double).
// Throws ConfigError naming the key, with `where` appended (" (at file:3:5)").
ConfigValue check(const ConfigKeyInfo& k, const ConfigValue& v, const std::string& where);
// Override text parsed per the key's kind (true/false, integers, floats, strings with or without quotes).
ConfigValue parse_text(const ConfigKeyInfo& k, const std::string& text, const std::string& where);
// "a.b = value" → ("a.b", "value"), trimmed; throws on a missing '=' or key.
std::pair<std::string, std::string> split_assignment(const std::string& assignment, const std::string& where);
[[noreturn]] void throw_unknown_key(const std::vector<const ConfigKeyInfo*>& keys, const std::string& key,
                                    const std::string& where);
// Every `section.name = value` of a TOML file, sorted by section and name (toml++ keeps a table
// sorted), as (key, value, where-of-value, where-of-key); structural errors (a bare key, a nested
// table, an array) are thrown here.
struct FileEntry {
  std::string key;
  ConfigValue value;
  std::string where, key_where;
};
std::vector<FileEntry> read_toml_file(const std::string& file, const std::vector<const ConfigKeyInfo*>& keys);
// Markdown reference tables, one per section: key | type | default | allowed | meaning.
std::string reference_tables(const std::vector<const ConfigKeyInfo*>& keys, const std::vector<ConfigValue>& defaults);
std::string_view section_of(std::string_view key);
std::string_view leaf_of(std::string_view key);
}  // namespace config_detail

// A key of Config: its description and how to read and write its member.
template <class Config>
struct ConfigKey {
  ConfigKeyInfo info;
  std::function<ConfigValue(const Config&)> get;
  std::function<void(Config&, const ConfigValue&)> set;  // the value is already checked
};

// A key from an accessor returning a reference to the member: the member's type decides the kind
// (bool; int, long, long long, unsigned long: integer; double: real; std::string: choice if `choices`
// is not empty, else text).
template <class Config, class Accessor>
ConfigKey<Config> config_key(std::string name, Accessor field, ConfigLimits range, std::string choices, std::string doc) {
  using T = std::remove_reference_t<decltype(field(std::declval<Config&>()))>;
  ConfigKey<Config> k;
  k.info.name = std::move(name);
  k.info.limits = range;
  k.info.choices = std::move(choices);
  k.info.doc = std::move(doc);
  if constexpr (std::is_same_v<T, bool>) {
    k.info.kind = ConfigKind::boolean;
  } else if constexpr (std::is_integral_v<T>) {
    k.info.kind = ConfigKind::integer;
  } else if constexpr (std::is_same_v<T, double>) {
    k.info.kind = ConfigKind::real;
  } else {
    static_assert(std::is_same_v<T, std::string>, "config members are bool, integers, double or std::string");
    k.info.kind = k.info.choices.empty() ? ConfigKind::text : ConfigKind::choice;
  }
  k.get = [field](const Config& c) -> ConfigValue {
    const T& v = field(const_cast<Config&>(c));  // the accessors take a mutable reference; this only reads
    if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
      return static_cast<long long>(v);
    } else {
      return v;
    }
  };
  k.set = [field](Config& c, const ConfigValue& v) {
    if constexpr (std::is_same_v<T, bool>) {
      field(c) = std::get<bool>(v);
    } else if constexpr (std::is_integral_v<T>) {
      field(c) = static_cast<T>(std::get<long long>(v));  // in range, so it fits
    } else if constexpr (std::is_same_v<T, double>) {
      field(c) = std::get<double>(v);
    } else {
      field(c) = std::get<std::string>(v);
    }
  };
  return k;
}

// The name and the accessor from one expression, so that a typo cannot pair a name with another member.
#define SAPPS_CONFIG_KEY(Config, section, member) \
  #section "." #member, [](Config& c) -> auto& { return c.section.member; }

template <class Config>
class ConfigRegistry {
 public:
  explicit ConfigRegistry(std::vector<ConfigKey<Config>> keys) : keys_(std::move(keys)) {}

  // The keys of an inner config (a member of Config reached by `inner`), e.g. the AO env's keys of a
  // training config: they read, check and write the inner struct's members.
  template <class Inner, class InnerAccessor>
  void add_nested(const ConfigRegistry<Inner>& registry, InnerAccessor inner) {
    for (const ConfigKey<Inner>& k : registry.keys()) {
      ConfigKey<Config> n;
      n.info = k.info;
      n.get = [get = k.get, inner](const Config& c) { return get(inner(const_cast<Config&>(c))); };
      n.set = [set = k.set, inner](Config& c, const ConfigValue& v) { set(inner(c), v); };
      keys_.push_back(std::move(n));
    }
  }

  const std::vector<ConfigKey<Config>>& keys() const { return keys_; }
  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const auto& k : keys_) out.push_back(k.info.name);
    return out;
  }
  const ConfigKey<Config>* find(std::string_view name) const {
    for (const auto& k : keys_)
      if (k.info.name == name) return &k;
    return nullptr;
  }
  const ConfigKey<Config>& require(const std::string& name, const std::string& where = "") const {
    if (const auto* k = find(name)) return *k;
    config_detail::throw_unknown_key(infos(), name, where);
  }

  // Checks and stores one value (type, range, choices; an unknown key is an error with a suggestion).
  void set(Config& c, const std::string& key, const ConfigValue& v, const std::string& where) const {
    const ConfigKey<Config>& k = require(key, where);
    k.set(c, config_detail::check(k.info, v, where));
  }
  ConfigValue get(const Config& c, const std::string& key) const { return require(key).get(c); }
  std::string value_string(const Config& c, const std::string& key) const {
    return config_detail::value_text(get(c, key), false);
  }

  // "section.name=value", parsed per the key's kind and checked.
  void apply_override(Config& c, const std::string& assignment) const {
    const std::string where = " (in override '" + assignment + "')";
    const auto [key, text] = config_detail::split_assignment(assignment, where);
    const ConfigKey<Config>& k = require(key, where);
    k.set(c, config_detail::check(k.info, config_detail::parse_text(k.info, text, where), where));
  }

  // Every key of a TOML file (all must be registry keys). Each is checked on its own, so their order
  // (sorted, not as written) changes only which of several bad keys is reported first.
  void apply_file(Config& c, const std::string& file) const {
    for (const auto& e : config_detail::read_toml_file(file, infos())) {
      const ConfigKey<Config>& k = require(e.key, e.key_where);
      k.set(c, config_detail::check(k.info, e.value, e.where));
    }
  }

  // Every key against its own range (a struct filled in code bypasses the checks of set()).
  void check_ranges(const Config& c) const {
    for (const auto& k : keys_) config_detail::check(k.info, k.get(c), "");
  }

  // [section] blocks of `name = value`, every key in registry order; reading it back gives the same
  // values exactly (doubles in shortest round-trip form).
  std::string to_toml(const Config& c) const {
    std::string out;
    std::string_view section;
    for (const auto& k : keys_) {
      if (config_detail::section_of(k.info.name) != section) {
        section = config_detail::section_of(k.info.name);
        out += "\n[" + std::string(section) + "]\n";
      }
      out += std::string(config_detail::leaf_of(k.info.name)) + " = " + config_detail::value_text(k.get(c), true) + "\n";
    }
    return out;
  }

  std::vector<std::string> differences(const Config& a, const Config& b) const {
    std::vector<std::string> out;
    for (const auto& k : keys_)
      if (k.get(a) != k.get(b)) out.push_back(k.info.name);
    return out;
  }

  // Markdown tables of every key with the defaults of `defaults`.
  std::string reference_tables(const Config& defaults) const {
    std::vector<ConfigValue> values;
    for (const auto& k : keys_) values.push_back(k.get(defaults));
    return config_detail::reference_tables(infos(), values);
  }

 private:
  std::vector<const ConfigKeyInfo*> infos() const {
    std::vector<const ConfigKeyInfo*> out;
    for (const auto& k : keys_) out.push_back(&k.info);
    return out;
  }

  std::vector<ConfigKey<Config>> keys_;
};

}  // namespace sapps
