// The struct-independent half of the config registry: formatting, checking, parsing overrides and
// TOML files, suggestions for unknown keys, Markdown reference tables.
#include "core/config_registry.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <toml++/toml.h>

#include "core/error.hpp"

namespace sapps::config_detail {
namespace {

const char* kind_name(ConfigKind kind) {
  switch (kind) {
    case ConfigKind::boolean: return "bool";
    case ConfigKind::integer: return "int";
    case ConfigKind::real: return "float";
    case ConfigKind::choice: return "enum";
    case ConfigKind::text: return "string";
  }
  return "?";
}

// What a value of this kind must look like, for "expected ..." messages.
std::string expected_phrase(ConfigKind kind) {
  switch (kind) {
    case ConfigKind::boolean: return "a boolean (true or false)";
    case ConfigKind::integer: return "an integer";
    case ConfigKind::real: return "a float (an integer is accepted)";
    case ConfigKind::choice:
    case ConfigKind::text: return "a string";
  }
  return "?";
}

const char* value_kind_name(const ConfigValue& v) {
  switch (v.index()) {
    case 0: return "a boolean";
    case 1: return "an integer";
    case 2: return "a float";
    default: return "a string";
  }
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

bool is_section(const std::vector<const ConfigKeyInfo*>& keys, std::string_view name) {
  for (const ConfigKeyInfo* k : keys)
    if (section_of(k->name) == name) return true;
  return false;
}

bool is_key(const std::vector<const ConfigKeyInfo*>& keys, std::string_view name) {
  for (const ConfigKeyInfo* k : keys)
    if (k->name == name) return true;
  return false;
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

// Empty if v is allowed, else the reason ("must be > 0, got -1").
std::string numeric_violation(const ConfigKeyInfo& k, double v, const std::string& shown) {
  const ConfigLimits& l = k.limits;
  const bool ok = (std::isfinite(v) || (l.infinite_ok && !std::isnan(v))) && (l.lo_open ? v > l.lo : v >= l.lo) && (l.hi_open ? v < l.hi : v <= l.hi) &&
                  (!l.even || std::fmod(v, 2.0) == 0.0);
  if (ok) return "";
  return "must be " + describe_allowed(k) + ", got " + shown;
}

bool is_choice(const std::string& choices, const std::string& v) {
  std::string_view rest = choices;
  while (true) {
    const auto bar = rest.find('|');
    if (rest.substr(0, bar) == v) return true;
    if (bar == std::string_view::npos) return false;
    rest.remove_prefix(bar + 1);
  }
}

// Offset of the first byte that is not part of well-formed UTF-8 (no overlong forms, surrogates or
// code points above U+10FFFF), or npos. TOML files hold only such text, so a value that is not could
// not be written back.
std::size_t first_bad_utf8(const std::string& s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const unsigned char c = s[i];
    if (c < 0x80) {
      ++i;
      continue;
    }
    std::size_t n = 0;                   // continuation bytes
    unsigned char lo = 0x80, hi = 0xBF;  // allowed range of the first of them
    if (c >= 0xC2 && c <= 0xDF) n = 1;
    else if (c == 0xE0) n = 2, lo = 0xA0;
    else if (c == 0xED) n = 2, hi = 0x9F;
    else if (c >= 0xE1 && c <= 0xEF) n = 2;
    else if (c == 0xF0) n = 3, lo = 0x90;
    else if (c == 0xF4) n = 3, hi = 0x8F;
    else if (c >= 0xF1 && c <= 0xF3) n = 3;
    else return i;
    if (s.size() - i <= n) return i;  // cut short
    for (std::size_t k = 1; k <= n; ++k) {
      const unsigned char b = s[i + k];
      if (k == 1 ? (b < lo || b > hi) : (b < 0x80 || b > 0xBF)) return i;
    }
    i += n + 1;
  }
  return std::string::npos;
}

std::string located(const std::string& file, const toml::source_region& where) {
  const auto& b = where.begin;
  return " (at " + file + ":" + std::to_string(b.line) + ":" + std::to_string(b.column) + ")";
}

const char* toml_type_name(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::date: return "a date";
    case toml::node_type::time: return "a time";
    case toml::node_type::date_time: return "a date-time";
    default: return "an unsupported value";
  }
}

const ConfigKeyInfo* find(const std::vector<const ConfigKeyInfo*>& keys, std::string_view name) {
  for (const ConfigKeyInfo* k : keys)
    if (k->name == name) return k;
  return nullptr;
}

}  // namespace

std::string_view section_of(std::string_view key) { return key.substr(0, key.find('.')); }
std::string_view leaf_of(std::string_view key) {
  const auto dot = key.rfind('.');
  return dot == std::string_view::npos ? key : key.substr(dot + 1);
}

std::string format_number(double v) {
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, res.ptr);
  const auto e = s.find('e');
  if (e == std::string::npos) return s;
  std::string mantissa = s.substr(0, e), exponent = s.substr(e + 1);
  std::string sign;
  if (!exponent.empty() && (exponent[0] == '+' || exponent[0] == '-')) {
    if (exponent[0] == '-') sign = "-";
    exponent.erase(0, 1);
  }
  exponent.erase(0, std::min(exponent.find_first_not_of('0'), exponent.size() - 1));
  return mantissa + "e" + sign + exponent;
}

std::string format_real(double v) {
  std::string s = format_number(v);
  if (s.find_first_of(".en") == std::string::npos) s += ".0";  // 'n' covers inf / nan
  return s;
}

std::string toml_quote(const std::string& s) {
  std::string out = "\"";
  for (unsigned char ch : s) {
    switch (ch) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (ch < 0x20 || ch == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", ch);
          out += buf;
        } else {
          out += char(ch);
        }
    }
  }
  return out + "\"";
}

std::string value_text(const ConfigValue& v, bool quote_strings) {
  switch (v.index()) {
    case 0: return std::get<bool>(v) ? "true" : "false";
    case 1: return std::to_string(std::get<long long>(v));
    case 2: return format_real(std::get<double>(v));
    default: return quote_strings ? toml_quote(std::get<std::string>(v)) : std::get<std::string>(v);
  }
}

std::string describe_allowed(const ConfigKeyInfo& k) {
  switch (k.kind) {
    case ConfigKind::boolean: return "true or false";
    case ConfigKind::text: return "any string";
    case ConfigKind::choice: return "one of " + k.choices;
    default: break;
  }
  const ConfigLimits& l = k.limits;
  auto num = [&](double v) { return k.kind == ConfigKind::integer ? std::to_string((long long)v) : format_number(v); };
  std::string s;
  const bool has_lo = std::isfinite(l.lo), has_hi = std::isfinite(l.hi);
  if (has_lo && has_hi) {
    s = std::string("in ") + (l.lo_open ? "(" : "[") + num(l.lo) + ", " + num(l.hi) + (l.hi_open ? ")" : "]");
  } else if (has_lo) {
    s = (l.lo_open ? "> " : ">= ") + num(l.lo);
  } else if (has_hi) {
    s = (l.hi_open ? "< " : "<= ") + num(l.hi);
  } else {
    s = l.infinite_ok ? "any value, ±inf included" : "any finite value";
  }
  if (l.even) s += " and even";
  return s;
}

ConfigValue check(const ConfigKeyInfo& k, const ConfigValue& v, const std::string& where) {
  auto wrong_type = [&]() {
    return ConfigError(k.name, "expected " + expected_phrase(k.kind) + ", got " + value_kind_name(v) + where);
  };
  switch (k.kind) {
    case ConfigKind::boolean:
      if (!std::holds_alternative<bool>(v)) throw wrong_type();
      return v;
    case ConfigKind::integer: {
      if (!std::holds_alternative<long long>(v)) throw wrong_type();
      const long long x = std::get<long long>(v);
      const std::string bad = numeric_violation(k, double(x), std::to_string(x));
      if (!bad.empty()) throw ConfigError(k.name, bad + where);
      return v;
    }
    case ConfigKind::real: {
      double x;
      if (const auto* i = std::get_if<long long>(&v)) {
        x = double(*i);
      } else if (const auto* d = std::get_if<double>(&v)) {
        x = *d;
      } else {
        throw wrong_type();
      }
      const std::string bad = numeric_violation(k, x, format_number(x));
      if (!bad.empty()) throw ConfigError(k.name, bad + where);
      return x;
    }
    case ConfigKind::choice:
    case ConfigKind::text: {
      if (!std::holds_alternative<std::string>(v)) throw wrong_type();
      const std::string& s = std::get<std::string>(v);
      if (const std::size_t bad = first_bad_utf8(s); bad != std::string::npos)
        throw ConfigError(k.name, "is not valid UTF-8 text (byte " + std::to_string(bad) + " of the value)" + where);
      if (k.kind == ConfigKind::choice && !is_choice(k.choices, s))
        throw ConfigError(k.name, "must be " + describe_allowed(k) + ", got " + toml_quote(s) + where);
      return v;
    }
  }
  throw wrong_type();
}

ConfigValue parse_text(const ConfigKeyInfo& k, const std::string& raw, const std::string& where) {
  std::string text = raw;
  if (k.kind == ConfigKind::choice || k.kind == ConfigKind::text) {
    if (text.size() >= 2 && (text.front() == '"' || text.front() == '\'') && text.back() == text.front())
      text = text.substr(1, text.size() - 2);
    return text;
  }
  if (k.kind == ConfigKind::boolean) {
    if (text == "true") return true;
    if (text == "false") return false;
    throw ConfigError(k.name, "expected " + expected_phrase(k.kind) + ", got '" + text + "'" + where);
  }
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (first != last && *first == '+') ++first;  // from_chars does not take a leading '+'
  if (k.kind == ConfigKind::integer) {
    long long x = 0;
    const auto res = std::from_chars(first, last, x);
    if (first != last && res.ec == std::errc() && res.ptr == last) return x;
    if (res.ec == std::errc::result_out_of_range)
      throw ConfigError(k.name, "integer '" + text + "' is too large" + where);
    throw ConfigError(k.name, "expected " + expected_phrase(k.kind) + ", got '" + text + "'" + where);
  }
  double x = 0;
  const auto res = std::from_chars(first, last, x);
  if (first != last && res.ec == std::errc() && res.ptr == last) return x;
  throw ConfigError(k.name, "expected " + expected_phrase(k.kind) + ", got '" + text + "'" + where);
}

std::pair<std::string, std::string> split_assignment(const std::string& assignment, const std::string& where) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos)
    throw ConfigError(trim(assignment), "malformed override: expected section.name=value" + where);
  const std::string key = trim(assignment.substr(0, eq));
  if (key.empty()) throw ConfigError(key, "malformed override: no key before '='" + where);
  return {key, trim(assignment.substr(eq + 1))};
}

// "unknown key; did you mean X?" with X the closest key by edit distance if it is near enough,
// otherwise a key with the same name in another section (sim.r0 → atmosphere.r0); else the keys of
// the section, or the sections.
void throw_unknown_key(const std::vector<const ConfigKeyInfo*>& keys, const std::string& key, const std::string& where) {
  const ConfigKeyInfo* best = nullptr;
  std::size_t best_d = std::numeric_limits<std::size_t>::max();
  for (const ConfigKeyInfo* k : keys) {
    const std::size_t d = edit_distance(key, k->name);
    if (d < best_d) best_d = d, best = k;
  }
  if (best_d > std::max<std::size_t>(3, key.size() / 3)) {
    best = nullptr;
    for (const ConfigKeyInfo* k : keys)
      if (!best && leaf_of(k->name) == leaf_of(key)) best = k;
  }
  std::string msg = "unknown key";
  if (best) {
    msg += "; did you mean " + best->name + "?";
  } else if (is_section(keys, section_of(key))) {
    msg += "; the keys of [" + std::string(section_of(key)) + "] are:";
    for (const ConfigKeyInfo* k : keys)
      if (section_of(k->name) == section_of(key)) msg += " " + std::string(leaf_of(k->name));
  } else {
    msg += "; the sections are:";
    std::vector<std::string_view> seen;
    for (const ConfigKeyInfo* k : keys) {
      const std::string_view s = section_of(k->name);
      if (std::find(seen.begin(), seen.end(), s) == seen.end()) seen.push_back(s), msg += " [" + std::string(s) + "]";
    }
  }
  throw ConfigError(key, msg + where);
}

std::vector<FileEntry> read_toml_file(const std::string& file, const std::vector<const ConfigKeyInfo*>& keys) {
  toml::table root;
  try {
    root = toml::parse_file(file);
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    throw ConfigError(file, "malformed TOML at line " + std::to_string(b.line) + ", column " +
                                std::to_string(b.column) + ": " + std::string(e.description()));
  }
  std::vector<FileEntry> out;
  for (const auto& [section_key, section_node] : root) {
    const std::string section(section_key.str());
    const auto* table = section_node.as_table();
    if (!table) {
      const std::string where = located(file, section_key.source());
      if (is_section(keys, section)) throw ConfigError(section, "is a section: write its keys under [" + section + "]" + where);
      if (is_key(keys, section))
        throw ConfigError(section, "write it as " + std::string(leaf_of(section)) + " = ... under [" +
                                       std::string(section_of(section)) + "]" + where);
      throw_unknown_key(keys, section, where);
    }
    for (const auto& [name, node] : *table) {
      FileEntry e;
      e.key = section + "." + std::string(name.str());
      e.key_where = located(file, name.source());
      e.where = located(file, node.source());
      const ConfigKeyInfo* k = find(keys, e.key);
      if (!k) throw_unknown_key(keys, e.key, e.key_where);
      if (const auto* b = node.as_boolean()) {
        e.value = b->get();
      } else if (const auto* i = node.as_integer()) {
        e.value = static_cast<long long>(i->get());
      } else if (const auto* d = node.as_floating_point()) {
        e.value = d->get();
      } else if (const auto* s = node.as_string()) {
        e.value = s->get();
      } else {
        throw ConfigError(e.key, "expected " + expected_phrase(k->kind) + ", got " + toml_type_name(node) + e.where);
      }
      out.push_back(std::move(e));
    }
  }
  return out;
}

std::string reference_tables(const std::vector<const ConfigKeyInfo*>& keys, const std::vector<ConfigValue>& defaults) {
  auto md = [](const std::string& s) {  // a table cell: '|' would end the cell
    std::string out;
    for (char ch : s) out += ch == '|' ? std::string("\\|") : std::string(1, ch);
    return out;
  };
  std::ostringstream out;
  std::string_view section;
  for (size_t i = 0; i < keys.size(); ++i) {
    const ConfigKeyInfo& k = *keys[i];
    if (section_of(k.name) != section) {
      section = section_of(k.name);
      out << "\n## [" << section << "]\n\n| key | type | default | allowed | meaning |\n|---|---|---|---|---|\n";
    }
    std::string allowed = describe_allowed(k);
    if (k.kind == ConfigKind::choice) {  // list the choices as code
      allowed.clear();
      std::string_view rest = k.choices;
      while (true) {
        const auto bar = rest.find('|');
        allowed += (allowed.empty() ? "`" : " | `") + std::string(rest.substr(0, bar)) + "`";
        if (bar == std::string_view::npos) break;
        rest.remove_prefix(bar + 1);
      }
    }
    out << "| `" << k.name << "` | " << kind_name(k.kind) << " | `" << value_text(defaults[i], k.kind == ConfigKind::text)
        << "` | " << md(allowed) << " | " << md(k.doc) << " |\n";
  }
  return out.str();
}

}  // namespace sapps::config_detail
