// Reading, checking, writing and documenting TrainConfig, driven by one registry table (kKeys) for
// TrainConfig's own keys; the AO sections are handed to AoConfig's registry (envs/ao_config_io.hpp).
#include "exp/train_config_io.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <sstream>
#include <string_view>
#include <type_traits>
#include <variant>

#include <toml++/toml.h>

#include "core/error.hpp"
#include "envs/ao_config_io.hpp"

namespace sapps {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Allowed numeric range of a key: lo .. hi, each end open or closed.
struct Limits {
  double lo = -kInf, hi = kInf;
  bool lo_open = false, hi_open = false;
};

constexpr Limits at_least(double lo) { return {lo, kInf, false, false}; }
constexpr Limits closed(double lo, double hi) { return {lo, hi, false, false}; }
constexpr Limits open_closed(double lo, double hi) { return {lo, hi, true, false}; }
constexpr Limits open(double lo, double hi) { return {lo, hi, true, true}; }

// Where a key lives in TrainConfig: a function returning a reference to the member, so the member's
// C++ type decides the key's type and the table cannot disagree with the struct.
template <class T>
using FieldRef = T& (*)(TrainConfig&);
using Field = std::variant<FieldRef<bool>, FieldRef<int>, FieldRef<int64_t>, FieldRef<uint64_t>, FieldRef<double>,
                           FieldRef<std::string>>;

struct KeySpec {
  std::string_view name;     // "section.name"
  Field field;
  Limits limits;             // integer and float keys
  std::string_view choices;  // string keys: "a|b|c" (an enum), or empty for free text
  std::string_view doc;      // one line
};

// The name and the accessor from one expression, so that a typo cannot pair a name with another member.
#define SAPPS_KEY(section, member) #section "." #member, Field(+[](TrainConfig& c) -> auto& { return c.section.member; })

// ---------------------------------------------------------------------------------------------------
// THE REGISTRY: every key of TrainConfig's own sections, in struct order. Ranges are sanity bounds;
// defaults are read from TrainConfig{}. Every integer key has finite limits that fit its type.
// ---------------------------------------------------------------------------------------------------
const KeySpec kKeys[] = {
    // [env]
    {SAPPS_KEY(env, preset), {}, "", "AO env preset (a configs/ name such as thesis, or a .toml path) loaded before the file's AO sections"},
    {SAPPS_KEY(env, stack), closed(1, 64), "", "frame stack k of observations and actions (spec §4.1)"},

    // [network]
    {SAPPS_KEY(network, kind), {}, "ao|mlp", "ao: observation and action encoders + combiner (spec §4.2); mlp: [H, H] (spec §4.3)"},
    {SAPPS_KEY(network, hidden), closed(2, 8192), "", "hidden size H"},
    {SAPPS_KEY(network, activation), {}, "tanh|relu", "mlp only: hidden activation"},
    {SAPPS_KEY(network, max_action), closed(0, 1e6), "", "ao: mean = max_action·tanh(·), must be > 0; mlp: 0 = unbounded mean"},
    {SAPPS_KEY(network, log_std_init), closed(-20, 20), "", "initial state-independent log σ"},
    {SAPPS_KEY(network, last_layer_scale), closed(0, 10), "", "the mean layer's weights are multiplied by this after the orthogonal init"},

    // [ppo]
    {SAPPS_KEY(ppo, lr), open_closed(0, 1), "", "Adam learning rate"},
    {SAPPS_KEY(ppo, lr_decay), {}, "", "linear decay of the learning rate to 0 over the run, stepped once per collect"},
    {SAPPS_KEY(ppo, gamma), closed(0, 1), "", "discount γ"},
    {SAPPS_KEY(ppo, gae_lambda), closed(0, 1), "", "GAE λ"},
    {SAPPS_KEY(ppo, clip), open(0, 1), "", "policy ratio clip ε, also the value clip"},
    {SAPPS_KEY(ppo, value_clip), {}, "", "clip the value update to ±ε around the old value"},
    {SAPPS_KEY(ppo, norm_adv), {}, "", "per-minibatch advantage normalisation"},
    {SAPPS_KEY(ppo, recompute_adv), {}, "", "recompute GAE with the current critic at every repeat after the first"},
    {SAPPS_KEY(ppo, rew_norm), {}, "", "value targets scaled by the running std of the returns"},
    {SAPPS_KEY(ppo, vf_coef), closed(0, 100), "", "weight of the value loss"},
    {SAPPS_KEY(ppo, ent_coef), closed(0, 100), "", "weight of the entropy bonus"},
    {SAPPS_KEY(ppo, max_grad_norm), closed(0, 1e6), "", "global gradient norm clip over actor and critic; 0 = off"},
    {SAPPS_KEY(ppo, steps_per_collect), closed(1, 10'000'000), "", "env steps per collect, over all training envs; a multiple of train.envs"},
    {SAPPS_KEY(ppo, repeat_per_collect), closed(1, 10'000), "", "passes over each collected batch"},
    {SAPPS_KEY(ppo, batch_size), closed(1, 10'000'000), "", "minibatch size; the remainder joins the last minibatch, and a batch smaller than 2·batch_size is one minibatch"},
    {SAPPS_KEY(ppo, action_bound_method), {}, "clip|none", "clip: the env receives clip(sample, low, high) (the reference); none: the raw sample"},

    // [regulariser]
    {SAPPS_KEY(regulariser, kind), {}, "none|sapps|caps|lipsnet_g|lipsnet_l", "smoothness term added to every minibatch loss; lipsnet_* put a LipsNet block on the actor's combiner (spec §3)"},

    // [sapps]
    {SAPPS_KEY(sapps, lambda), closed(0, 1000), "", "λ_P, weight of the SAPPS term (spec §1.2)"},
    {SAPPS_KEY(sapps, c_hm), open_closed(0, 1e6), "", "c_hm: the target is ‖Δμ‖ = ‖Δs‖/c_hm"},
    {SAPPS_KEY(sapps, eta), open_closed(0, 1), "", "η, scale of the epsilons ε1, ε2"},
    {SAPPS_KEY(sapps, epsilon), {}, "half_normal|constant", "half_normal: ε = η·|N(0,1)| per element and call (the reference); constant: ε = η"},
    {SAPPS_KEY(sapps, distance), {}, "frame_mean|full", "‖Δs‖: frame_mean = mean over the stacked observation frames of the per-frame L2 (the reference); full = L2 of the whole state"},

    // [caps]
    {SAPPS_KEY(caps, lambda_t), closed(0, 1000), "", "λ_T, weight of the temporal term ‖μ(s′)−μ(s)‖ (spec §2)"},
    {SAPPS_KEY(caps, lambda_s), closed(0, 1000), "", "λ_S, weight of the spatial term ‖μ(s)−μ(s̄)‖"},
    {SAPPS_KEY(caps, sigma), closed(0, 1e6), "", "standard deviation of s̄ ~ N(s, σ²), in observation units"},
    {SAPPS_KEY(caps, noise_on), {}, "observations|state", "observations: noise on the stacked observation block only (the reference); state: on everything"},

    // [lipsnet]
    {SAPPS_KEY(lipsnet, k_init), closed(-100, 100), "", "G: pre-softplus initial K; L: offset of the K-net's output bias (spec §3.2)"},
    {SAPPS_KEY(lipsnet, lambda), closed(0, 1000), "", "weight of mean(K²)"},
    {SAPPS_KEY(lipsnet, eps), open_closed(0, 1), "", "ε of K·f(x)/(‖J‖_F + ε)"},
    {SAPPS_KEY(lipsnet, lr_k), open_closed(0, 1), "", "learning rate of K (its own Adam parameter group)"},
    {SAPPS_KEY(lipsnet, k_hidden), closed(2, 8192), "", "LipsNet-L: K-net sizes [2H, k_hidden, k_hidden/2, 1]"},
    {SAPPS_KEY(lipsnet, apply_k_regulariser), {}, "", "add λ·mean(K²) to the loss; false reproduces the reference, where it never reached the gradient"},

    // [train]
    {SAPPS_KEY(train, total_steps), closed(1, 1e12), "", "env steps of the whole run; >= train.steps_per_epoch"},
    {SAPPS_KEY(train, steps_per_epoch), closed(1, 1e10), "", "env steps between evaluations; a multiple of ppo.steps_per_collect"},
    {SAPPS_KEY(train, envs), closed(1, 4096), "", "training envs"},
    {SAPPS_KEY(train, threads), closed(1, 256), "", "env stepping threads; results do not depend on it"},
    {SAPPS_KEY(train, learner_threads), closed(1, 256), "", "BLAS threads of the returns and gradient steps (the env threads are idle then); results are repeatable for the same value, set it to the cores"},
    {SAPPS_KEY(train, checkpoint_every_epochs), closed(1, 1'000'000), "", "epochs between checkpoints"},

    // [eval]
    {SAPPS_KEY(eval, episodes), closed(1, 100'000), "", "deterministic test episodes per evaluation, one per test env"},
    {SAPPS_KEY(eval, every_epochs), closed(1, 1'000'000), "", "epochs between evaluations"},
    {SAPPS_KEY(eval, seed_offset), closed(0, 9e18), "", "test envs are seeded with sim.seed + offset, apart from the training envs"},
};

#undef SAPPS_KEY

// ---------------------------------------------------------------------------------------------------
// Kinds and formatting
// ---------------------------------------------------------------------------------------------------

enum class Kind { boolean, integer, real, choice, text };

Kind kind_of(const KeySpec& k) {
  switch (k.field.index()) {
    case 0: return Kind::boolean;
    case 1:
    case 2:
    case 3: return Kind::integer;
    case 4: return Kind::real;
    default: return k.choices.empty() ? Kind::text : Kind::choice;
  }
}

const char* kind_name(Kind kind) {
  switch (kind) {
    case Kind::boolean: return "bool";
    case Kind::integer: return "int";
    case Kind::real: return "float";
    case Kind::choice: return "enum";
    default: return "string";
  }
}

const char* expected_phrase(Kind kind) {
  switch (kind) {
    case Kind::boolean: return "a boolean (true or false)";
    case Kind::integer: return "an integer";
    case Kind::real: return "a number";
    default: return "a string";
  }
}

// Shortest decimal text that reads back as the same double, exponent without '+' and leading zeros.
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

// A TOML float literal: always recognisably a float ("10.0", not "10").
std::string format_real(double v) {
  std::string s = format_number(v);
  if (s.find_first_of(".en") == std::string::npos) s += ".0";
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

std::string choices_text(std::string_view choices) {  // "a|b" → "a, b"
  std::string out;
  for (char ch : choices) out += ch == '|' ? std::string(", ") : std::string(1, ch);
  return out;
}

// The allowed values in words: "> 0", "in [1, 4096]", "one of a, b, c".
std::string describe_allowed(const KeySpec& k) {
  const Kind kind = kind_of(k);
  if (kind == Kind::boolean) return "true or false";
  if (kind == Kind::text) return "any string";
  if (kind == Kind::choice) return "one of " + choices_text(k.choices);
  const Limits& l = k.limits;
  auto num = [&](double v) { return kind == Kind::integer ? std::to_string((long long)v) : format_number(v); };
  const bool has_lo = std::isfinite(l.lo), has_hi = std::isfinite(l.hi);
  if (has_lo && has_hi)
    return std::string("in ") + (l.lo_open ? "(" : "[") + num(l.lo) + ", " + num(l.hi) + (l.hi_open ? ")" : "]");
  if (has_lo) return (l.lo_open ? "> " : ">= ") + num(l.lo);
  if (has_hi) return (l.hi_open ? "< " : "<= ") + num(l.hi);
  return "any finite value";
}

// ---------------------------------------------------------------------------------------------------
// Registry look-up and suggestions (over TrainConfig's keys and the AO keys together)
// ---------------------------------------------------------------------------------------------------

std::string_view section_of(std::string_view key) { return key.substr(0, key.find('.')); }
std::string_view leaf_of(std::string_view key) {
  const auto dot = key.rfind('.');
  return dot == std::string_view::npos ? key : key.substr(dot + 1);
}

const KeySpec* find_key(std::string_view name) {
  for (const KeySpec& k : kKeys)
    if (k.name == name) return &k;
  return nullptr;
}

const std::vector<std::string>& ao_keys() {
  static const std::vector<std::string> keys = ao_config_keys();
  return keys;
}

bool is_ao_key(std::string_view name) { return std::find(ao_keys().begin(), ao_keys().end(), name) != ao_keys().end(); }

bool is_ao_section(std::string_view name) {
  for (const std::string& k : ao_keys())
    if (section_of(k) == name) return true;
  return false;
}

bool is_train_section(std::string_view name) {
  for (const KeySpec& k : kKeys)
    if (section_of(k.name) == name) return true;
  return false;
}

// Every key of a training file: TrainConfig's, then the AO config's.
std::vector<std::string> all_keys() {
  std::vector<std::string> keys;
  for (const KeySpec& k : kKeys) keys.emplace_back(k.name);
  keys.insert(keys.end(), ao_keys().begin(), ao_keys().end());
  return keys;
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

// "unknown key; did you mean X?" with X the closest key by edit distance if it is near enough,
// otherwise a key with the same name in another section (sapps.clip → ppo.clip).
[[noreturn]] void throw_unknown_key(const std::string& key, const std::string& where) {
  const std::vector<std::string> keys = all_keys();
  const std::string* best = nullptr;
  std::size_t best_d = std::numeric_limits<std::size_t>::max();
  for (const std::string& k : keys) {
    const std::size_t d = edit_distance(key, k);
    if (d < best_d) best_d = d, best = &k;
  }
  if (best_d > std::max<std::size_t>(3, key.size() / 3)) {
    best = nullptr;
    for (const std::string& k : keys)
      if (!best && leaf_of(k) == leaf_of(key)) best = &k;
  }
  std::string msg = "unknown key";
  if (best) {
    msg += "; did you mean " + *best + "?";
  } else if (is_train_section(section_of(key)) || is_ao_section(section_of(key))) {
    msg += "; the keys of [" + std::string(section_of(key)) + "] are:";
    for (const std::string& k : keys)
      if (section_of(k) == section_of(key)) msg += " " + std::string(leaf_of(k));
  } else {
    msg += "; the sections are:";
    std::string_view last;
    for (const std::string& k : keys)
      if (section_of(k) != last) last = section_of(k), msg += " [" + std::string(last) + "]";
  }
  throw ConfigError(key, msg + where);
}

// ---------------------------------------------------------------------------------------------------
// Checking and assigning one value
// ---------------------------------------------------------------------------------------------------

using Value = AoConfigValue;  // bool, long long, double, string: what a file or an override can hold

const char* value_kind_name(const Value& v) {
  switch (v.index()) {
    case 0: return "a boolean";
    case 1: return "an integer";
    case 2: return "a float";
    default: return "a string";
  }
}

// Empty if v is allowed, else the reason ("must be in (0, 1], got 2").
std::string numeric_violation(const KeySpec& k, double v, const std::string& shown) {
  const Limits& l = k.limits;
  const bool ok = std::isfinite(v) && (l.lo_open ? v > l.lo : v >= l.lo) && (l.hi_open ? v < l.hi : v <= l.hi);
  return ok ? "" : "must be " + describe_allowed(k) + ", got " + shown;
}

std::string choice_violation(const KeySpec& k, const std::string& v) {
  std::string_view rest = k.choices;
  while (true) {
    const auto bar = rest.find('|');
    if (rest.substr(0, bar) == v) return "";
    if (bar == std::string_view::npos) break;
    rest.remove_prefix(bar + 1);
  }
  return "must be " + describe_allowed(k) + ", got " + toml_quote(v);
}

// Type check, range check, then store. `where` is appended to messages (" (at file:3:5)").
void assign(TrainConfig& c, const KeySpec& k, const Value& v, const std::string& where) {
  const std::string key(k.name);
  const Kind kind = kind_of(k);
  auto wrong_type = [&]() {
    return ConfigError(key, std::string("expected ") + expected_phrase(kind) + ", got " + value_kind_name(v) + where);
  };
  switch (kind) {
    case Kind::boolean:
      if (!std::holds_alternative<bool>(v)) throw wrong_type();
      std::get<FieldRef<bool>>(k.field)(c) = std::get<bool>(v);
      return;
    case Kind::integer: {
      if (!std::holds_alternative<long long>(v)) throw wrong_type();
      const long long x = std::get<long long>(v);
      const std::string bad = numeric_violation(k, double(x), std::to_string(x));
      if (!bad.empty()) throw ConfigError(key, bad + where);
      // In range, so it fits: the limits of every integer key lie within its type.
      std::visit([&](auto f) {
        using T = std::remove_reference_t<decltype(f(c))>;
        if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) f(c) = static_cast<T>(x);
      }, k.field);
      return;
    }
    case Kind::real: {
      double x;
      if (const auto* i = std::get_if<long long>(&v)) {
        x = double(*i);
      } else if (const auto* d = std::get_if<double>(&v)) {
        x = *d;
      } else {
        throw wrong_type();
      }
      const std::string bad = numeric_violation(k, x, format_number(x));
      if (!bad.empty()) throw ConfigError(key, bad + where);
      std::get<FieldRef<double>>(k.field)(c) = x;
      return;
    }
    case Kind::choice:
    case Kind::text: {
      if (!std::holds_alternative<std::string>(v)) throw wrong_type();
      const std::string& s = std::get<std::string>(v);
      if (kind == Kind::choice) {
        const std::string bad = choice_violation(k, s);
        if (!bad.empty()) throw ConfigError(key, bad + where);
      }
      std::get<FieldRef<std::string>>(k.field)(c) = s;
      return;
    }
  }
}

// The stored value of a key (reading through the accessor; it does not modify c).
Value read(const TrainConfig& config, const KeySpec& k) {
  TrainConfig& c = const_cast<TrainConfig&>(config);  // the accessors take a mutable reference; we only read
  return std::visit([&](auto f) -> Value {
    using T = std::remove_reference_t<decltype(f(c))>;
    if constexpr (std::is_same_v<T, bool> || std::is_same_v<T, double> || std::is_same_v<T, std::string>) {
      return f(c);
    } else {
      return static_cast<long long>(f(c));
    }
  }, k.field);
}

std::string value_text(const Value& v, bool quote_strings) {
  switch (v.index()) {
    case 0: return std::get<bool>(v) ? "true" : "false";
    case 1: return std::to_string(std::get<long long>(v));
    case 2: return format_real(std::get<double>(v));
    default: return quote_strings ? toml_quote(std::get<std::string>(v)) : std::get<std::string>(v);
  }
}

// Parses override text per the key's kind.
Value parse_text(const KeySpec& k, std::string text, const std::string& where) {
  const std::string key(k.name);
  const Kind kind = kind_of(k);
  if (kind == Kind::choice || kind == Kind::text) {
    if (text.size() >= 2 && (text.front() == '"' || text.front() == '\'') && text.back() == text.front())
      text = text.substr(1, text.size() - 2);
    return text;
  }
  const auto bad = [&]() { return ConfigError(key, std::string("expected ") + expected_phrase(kind) + ", got '" + text + "'" + where); };
  if (kind == Kind::boolean) {
    if (text == "true") return true;
    if (text == "false") return false;
    throw bad();
  }
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (first != last && *first == '+') ++first;  // from_chars does not take a leading '+'
  if (kind == Kind::integer) {
    long long x = 0;
    const auto res = std::from_chars(first, last, x);
    if (first != last && res.ec == std::errc() && res.ptr == last) return x;
    if (res.ec == std::errc::result_out_of_range) throw ConfigError(key, "integer '" + text + "' is too large" + where);
    throw bad();
  }
  double x = 0;
  const auto res = std::from_chars(first, last, x);
  if (first != last && res.ec == std::errc() && res.ptr == last) return x;
  throw bad();
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

// "a.b=value" → ("a.b", "value"); throws on a missing '=' or key.
std::pair<std::string, std::string> split_assignment(const std::string& assignment, const std::string& where) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos) throw ConfigError(trim(assignment), "malformed override: expected section.name=value" + where);
  const std::string key = trim(assignment.substr(0, eq));
  if (key.empty()) throw ConfigError(key, "malformed override: no key before '='" + where);
  return {key, trim(assignment.substr(eq + 1))};
}

// ---------------------------------------------------------------------------------------------------
// TOML input
// ---------------------------------------------------------------------------------------------------

std::string located(const std::string& file, const toml::source_region& where) {
  const auto& b = where.begin;
  return " (at " + file + ":" + std::to_string(b.line) + ":" + std::to_string(b.column) + ")";
}

toml::table parse_toml(const std::string& file) {
  try {
    return toml::parse_file(file);
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    throw ConfigError(file, "malformed TOML at line " + std::to_string(b.line) + ", column " +
                                std::to_string(b.column) + ": " + std::string(e.description()));
  }
}

// One TOML value to a key of either registry; key_at: where the key is written (for unknown keys).
void apply_toml_value(TrainConfig& c, const std::string& key, const toml::source_region& key_at,
                      const toml::node& node, const std::string& file) {
  const KeySpec* k = find_key(key);
  if (!k && !is_ao_key(key)) throw_unknown_key(key, located(file, key_at));
  const std::string where = located(file, node.source());
  Value v;
  if (const auto* b = node.as_boolean()) {
    v = b->get();
  } else if (const auto* i = node.as_integer()) {
    v = static_cast<long long>(i->get());
  } else if (const auto* d = node.as_floating_point()) {
    v = d->get();
  } else if (const auto* s = node.as_string()) {
    v = s->get();
  } else {
    const char* what = node.is_table() ? "a table" : node.is_array() ? "an array" : "a date or time";
    throw ConfigError(key, std::string("expected a single value, got ") + what + where);
  }
  if (k) {
    assign(c, *k, v, where);
  } else {
    apply_ao_config_value(c.ao, key, v, where);
  }
}

void apply_toml_table(TrainConfig& c, const toml::table& root, const std::string& file) {
  for (const auto& [section_key, section_node] : root) {
    const std::string section(section_key.str());
    const auto* table = section_node.as_table();
    if (!table) {
      const std::string where = located(file, section_key.source());
      if (is_train_section(section) || is_ao_section(section))
        throw ConfigError(section, "is a section: write its keys under [" + section + "]" + where);
      throw_unknown_key(section, where);
    }
    for (const auto& [name, node] : *table)
      apply_toml_value(c, section + "." + std::string(name.str()), name.source(), node, file);
  }
}

std::string preset_list(const std::vector<std::string>& presets) {
  std::string list;
  for (const std::string& p : presets) list += (list.empty() ? "" : ", ") + p;
  return list.empty() ? "(none)" : list;
}

// Preset name → file; a name ending in ".toml" is a path.
std::string resolve_file(const std::string& name_or_file, const std::string& config_dir) {
  if (name_or_file.size() > 5 && name_or_file.ends_with(".toml")) {
    if (!std::filesystem::is_regular_file(name_or_file)) throw ConfigError(name_or_file, "no such config file");
    return name_or_file;
  }
  const std::string file = (std::filesystem::path(config_dir) / (name_or_file + ".toml")).string();
  if (!std::filesystem::is_regular_file(file))
    throw ConfigError(name_or_file, "unknown training preset; available presets: " +
                                        preset_list(train_config_presets(config_dir)) + " (the .toml files under " +
                                        config_dir + "/*/)");
  return file;
}

// The same rule as load_ao_config: a name without '/' and not ending in ".toml" is a preset of config_dir.
void require_ao_preset(const std::string& preset, const std::string& config_dir) {
  const bool is_path = preset.find('/') != std::string::npos || (preset.size() > 5 && preset.ends_with(".toml"));
  if (is_path || std::filesystem::is_regular_file(std::filesystem::path(config_dir) / (preset + ".toml"))) return;
  throw ConfigError("env.preset", "unknown AO preset " + toml_quote(preset) + "; available presets: " +
                                      preset_list(ao_config_presets(config_dir)) + " (the .toml files in " + config_dir + ")");
}

}  // namespace

// ---------------------------------------------------------------------------------------------------
// Public API
// ---------------------------------------------------------------------------------------------------

std::vector<std::string> train_config_presets(const std::string& config_dir) {
  namespace fs = std::filesystem;
  std::vector<std::string> names;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(config_dir, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    if (!it->is_regular_file(ec) || it->path().extension() != ".toml") continue;
    const fs::path rel = it->path().lexically_relative(config_dir);
    if (rel.has_parent_path()) names.push_back((rel.parent_path() / rel.stem()).generic_string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::vector<std::string> train_config_keys() {
  std::vector<std::string> keys;
  for (const KeySpec& k : kKeys) keys.emplace_back(k.name);
  return keys;
}

TrainConfig load_train_config(const std::string& name_or_file, const std::vector<std::string>& overrides,
                              const std::string& config_dir) {
  TrainConfig c;
  std::string file;
  toml::table root;
  if (!name_or_file.empty()) {
    file = resolve_file(name_or_file, config_dir);
    root = parse_toml(file);
  }

  // The AO preset first: the file's AO sections and the AO overrides apply on top of it.
  TrainConfig scratch;
  if (const auto* env = root["env"].as_table())
    if (const auto* preset = env->get("preset")) apply_toml_value(scratch, "env.preset", preset->source(), *preset, file);
  for (const std::string& o : overrides)
    if (split_assignment(o, " (in override '" + o + "')").first == "env.preset") apply_train_override(scratch, o);
  require_ao_preset(scratch.env.preset, config_dir);
  c.ao = load_ao_config(scratch.env.preset, {}, config_dir);

  apply_toml_table(c, root, file);
  for (const std::string& o : overrides) apply_train_override(c, o);
  validate_train_config(c);
  return c;
}

void apply_train_override(TrainConfig& c, const std::string& assignment) {
  const std::string where = " (in override '" + assignment + "')";
  const auto [key, text] = split_assignment(assignment, where);
  if (const KeySpec* k = find_key(key)) {
    assign(c, *k, parse_text(*k, text, where), where);
  } else if (is_ao_key(key)) {
    apply_override(c.ao, assignment);
  } else {
    throw_unknown_key(key, where);
  }
}

void validate_train_config(const TrainConfig& c) {
  // Every key against its own range (a struct filled in code bypasses the checks of assign()).
  TrainConfig scratch;
  for (const KeySpec& k : kKeys) assign(scratch, k, read(c, k), "");
  validate_ao_config(c.ao);

  // Cross-key checks: what the collector, the trainer and the networks need.
  const auto n = [](long long v) { return std::to_string(v); };
  if (c.ppo.steps_per_collect % c.train.envs != 0)
    throw ConfigError("ppo.steps_per_collect", "must be a multiple of train.envs (every env steps equally per collect), got " +
                                                   n(c.ppo.steps_per_collect) + " with train.envs = " + n(c.train.envs));
  if (c.train.steps_per_epoch % c.ppo.steps_per_collect != 0)
    throw ConfigError("train.steps_per_epoch", "must be a multiple of ppo.steps_per_collect, got " +
                                                   n(c.train.steps_per_epoch) + " with ppo.steps_per_collect = " +
                                                   n(c.ppo.steps_per_collect));
  if (c.train.total_steps < c.train.steps_per_epoch)
    throw ConfigError("train.total_steps", "must be >= train.steps_per_epoch = " + n(c.train.steps_per_epoch) + ", got " +
                                               n(c.train.total_steps));
  if (c.network.kind == "ao" && c.network.max_action <= 0)
    throw ConfigError("network.max_action", "must be > 0 with network.kind = ao (mean = max_action·tanh), got " +
                                                format_number(c.network.max_action));
  if (c.regulariser.kind.starts_with("lipsnet") && c.network.kind != "ao")
    throw ConfigError("regulariser.kind", "lipsnet_g and lipsnet_l need network.kind = ao (LipsNet sits on its combiner), got " +
                                              toml_quote(c.network.kind));
}

std::string train_config_to_toml(const TrainConfig& c) {
  std::ostringstream out;
  out << "# Training configuration, every key (written by sapps::train_config_to_toml).\n";
  std::string_view section;
  for (const KeySpec& k : kKeys) {
    if (section_of(k.name) != section) {
      section = section_of(k.name);
      out << "\n[" << section << "]\n";
    }
    out << leaf_of(k.name) << " = " << value_text(read(c, k), true) << "\n";
  }
  out << "\n" << ao_config_to_toml(c.ao);
  return out.str();
}

std::string train_config_reference_markdown() {
  auto md = [](const std::string& s) {  // a table cell: '|' would end the cell
    std::string out;
    for (char ch : s) out += ch == '|' ? std::string("\\|") : std::string(1, ch);
    return out;
  };
  const TrainConfig defaults;
  std::ostringstream out;
  out << "# Training configuration keys\n\n"
         "<!-- Generated by sapps::train_config_reference_markdown() from the registry in exp/train_config_io.cpp.\n"
         "     Do not edit by hand: run `SAPPS_REGENERATE_DOCS=1 <build>/tests/test_exp` to rewrite it. -->\n\n"
         "A training configuration is a preset of `configs/` named by its path without `.toml` "
         "(`ao/v50/sapps` is `configs/ao/v50/sapps.toml`) or any `.toml` file, followed by overrides "
         "`section.name=value` applied in order. Besides the sections below, a file may hold any section of the "
         "AO environment (`[sim]`, `[atmosphere]`, `[dm]`, ...: `docs/config.md`), and an override may name any "
         "AO key (`atmosphere.velocity=500`).\n\n"
         "Order: the defaults below (those of `TrainConfig` in `exp/train_config.hpp` and `rl/ppo_config.hpp`); "
         "the AO environment loaded from `env.preset` (taken from the last `env.preset=` override, else from the "
         "file); every other key of the file; the overrides; then the checks. Unknown keys, wrong types, values "
         "outside the allowed range and unknown enum values are errors naming the key. An integer is accepted for "
         "a float.\n\n"
         "Cross-key checks: `ppo.steps_per_collect` is a multiple of `train.envs`; `train.steps_per_epoch` is a "
         "multiple of `ppo.steps_per_collect`; `train.total_steps` >= `train.steps_per_epoch`; with "
         "`network.kind = ao`, `network.max_action` > 0; `regulariser.kind = lipsnet_g` or `lipsnet_l` needs "
         "`network.kind = ao`.\n\n"
         "The presets of `configs/ao/` (`v5`, `v50`, `v500`: the thesis's dynamic 5, 50 and 500 m/s runs; "
         "`quasi_static_dr0_2`, `quasi_static_dr0_5`: frozen screens at D/r0 = 2 and 5), each as `ppo`, `sapps`, "
         "`caps`, `lipsnet_g` and `lipsnet_l`, write out the values of shared/spec/rl-reference.md §5.2.\n";
  std::string_view section;
  for (const KeySpec& k : kKeys) {
    if (section_of(k.name) != section) {
      section = section_of(k.name);
      out << "\n## [" << section << "]\n\n| key | type | default | allowed | meaning |\n|---|---|---|---|---|\n";
    }
    const Kind kind = kind_of(k);
    std::string allowed = describe_allowed(k);
    if (kind == Kind::choice) {  // list the choices as code
      allowed.clear();
      std::string_view rest = k.choices;
      while (true) {
        const auto bar = rest.find('|');
        allowed += (allowed.empty() ? "`" : " | `") + std::string(rest.substr(0, bar)) + "`";
        if (bar == std::string_view::npos) break;
        rest.remove_prefix(bar + 1);
      }
    }
    out << "| `" << k.name << "` | " << kind_name(kind) << " | `" << value_text(read(defaults, k), kind == Kind::text)
        << "` | " << md(allowed) << " | " << md(std::string(k.doc)) << " |\n";
  }
  return out.str();
}

}  // namespace sapps
