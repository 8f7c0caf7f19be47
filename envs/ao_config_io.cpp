// Reading, checking, writing and documenting AoConfig, all driven by one registry table (kKeys).
#include "envs/ao_config_io.hpp"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>
#include <string_view>
#include <type_traits>
#include <variant>

#include <toml++/toml.h>

#include "core/error.hpp"

namespace sapps {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Allowed numeric range of a key: lo .. hi, each end open or closed; optionally even integers only.
struct Limits {
  double lo = -kInf, hi = kInf;
  bool lo_open = false, hi_open = false;
  bool even = false;
};

constexpr Limits any_value() { return {}; }
constexpr Limits greater_than(double lo) { return {lo, kInf, true, false, false}; }
constexpr Limits at_least(double lo) { return {lo, kInf, false, false, false}; }
constexpr Limits closed(double lo, double hi) { return {lo, hi, false, false, false}; }
constexpr Limits open_closed(double lo, double hi) { return {lo, hi, true, false, false}; }
constexpr Limits open(double lo, double hi) { return {lo, hi, true, true, false}; }
constexpr Limits even_in(double lo, double hi) { return {lo, hi, false, false, true}; }

// Where a key lives in AoConfig: a function returning a reference to the member. The member's C++
// type decides the key's type (bool, integer, float, string), so the table cannot disagree with the struct.
template <class T>
using FieldRef = T& (*)(AoConfig&);
using Field = std::variant<FieldRef<bool>, FieldRef<int>, FieldRef<long long>, FieldRef<double>, FieldRef<std::string>>;

struct KeySpec {
  std::string_view name;     // "section.name"
  Field field;
  Limits limits;             // int and float keys
  std::string_view choices;  // string keys: "a|b|c" (an enum), or empty for free text
  std::string_view doc;      // one line
};

// The name and the accessor from one expression, so that a typo cannot pair a name with another member.
#define SAPPS_KEY(section, member) #section "." #member, Field(+[](AoConfig& c) -> auto& { return c.section.member; })

// ---------------------------------------------------------------------------------------------------
// THE REGISTRY: every key of AoConfig, in struct order. Ranges are physical sanity bounds; "0 = auto"
// keys have a ">= 0" range. Defaults are not repeated here: they are read from AoConfig{}.
// ---------------------------------------------------------------------------------------------------
const KeySpec kKeys[] = {
    // [sim]
    {SAPPS_KEY(sim, precision), {}, "float64|float32", "arithmetic of the simulation: float64 reproduces the reference, float32 is the fast path"},
    {SAPPS_KEY(sim, seed), at_least(0), "", "base seed; env i of a vector env uses RNG stream i"},
    {SAPPS_KEY(sim, pupil_pixels), even_in(16, 2048), "", "pupil grid pixels per axis (the grid spans the telescope diameter)"},
    {SAPPS_KEY(sim, telescope_diameter), open_closed(0, 50), "", "telescope / pupil diameter D, m"},
    {SAPPS_KEY(sim, wavelength), closed(1e-7, 2e-5), "", "operating wavelength of everything simulated (atmosphere, DM, fibre, detector), m"},
    {SAPPS_KEY(sim, science_wavelength), closed(1e-7, 2e-5), "", "science wavelength: DM scale c_mult·λ_sci and Strehl, m"},

    // [atmosphere]
    {SAPPS_KEY(atmosphere, enabled), {}, "", "false = no turbulence (flat incoming wavefront)"},
    {SAPPS_KEY(atmosphere, mode), {}, "quasi_static|semi_dynamic|dynamic", "quasi_static: one frozen screen per env; semi_dynamic: screen regenerated at reset; dynamic: frozen flow at atmosphere.velocity"},
    {SAPPS_KEY(atmosphere, r0), greater_than(0), "", "Fried parameter at atmosphere.r0_wavelength, m"},
    {SAPPS_KEY(atmosphere, r0_wavelength), closed(1e-7, 2e-5), "", "wavelength at which r0 is quoted, m (r0 scales as λ^(6/5))"},
    {SAPPS_KEY(atmosphere, outer_scale), greater_than(0), "", "von Kármán outer scale L0, m"},
    {SAPPS_KEY(atmosphere, velocity), closed(0, 500), "", "wind speed along +x in dynamic mode, m/s"},
    {SAPPS_KEY(atmosphere, time_step), open_closed(0, 1), "", "simulated time per env step Δt, s"},
    {SAPPS_KEY(atmosphere, screen_file), {}, "", "initial screen from a .npy file (radians at sim.wavelength, pupil_pixels²); empty = random screen"},
    {SAPPS_KEY(atmosphere, shift_interpolation), {}, "spline5|cubic|linear", "sub-pixel shift of the moving screen: spline5 = the reference's quintic B-spline, cubic, linear"},
    {SAPPS_KEY(atmosphere, static_oversampling), closed(1, 64), "", "low-frequency refinement factor of the initial screen's spectrum (1 = none)"},
    {SAPPS_KEY(atmosphere, stencil_extra_pixel_p), closed(0.001, 1), "", "extrusion stencil: the extra pixel of each row lies a geometric(p) number of pixels from the edge; 0.5 is the reference (its screens lose large-scale x structure, D_x(120 px) about 17% low); 0.05 restores the statistics"},

    // [dm]
    {SAPPS_KEY(dm, type), {}, "modal|zonal", "deformable mirror: modal (a mode basis) or zonal (actuators with Gaussian influence)"},
    {SAPPS_KEY(dm, basis), {}, "zernike|disk_harmonic", "modal mode basis (each mode divided by its peak-to-peak on the grid)"},
    {SAPPS_KEY(dm, num_modes), closed(2, 1000), "", "modal: modes in the basis (Zernike: Noll 1..num_modes); the first, piston, is fixed at dm.piston_weight, the others are the action"},
    {SAPPS_KEY(dm, normalisation), {}, "reference_std|stroke", "reference_std: surface rescaled to std c_mult·λ_sci over the full grid; stroke: physical stroke, no rescaling"},
    {SAPPS_KEY(dm, c_mult), open_closed(0, 10), "", "reference_std: surface std over the full grid = c_mult·sim.science_wavelength"},
    {SAPPS_KEY(dm, piston_weight), closed(0, 10), "", "fixed piston coefficient (reference c_mode1); 0 = no piston"},
    {SAPPS_KEY(dm, c_rand), open_closed(0, 100), "", "action divisors are radial order + (c_rand − 1): w = [1,1,2,2,2,3,3,3,3] for 1"},
    {SAPPS_KEY(dm, stroke), open_closed(0, 1e-4), "", "stroke: |action| = 1 moves a mode coefficient by this much surface, m"},
    {SAPPS_KEY(dm, actuators_across), closed(2, 128), "", "zonal: actuators across the pupil diameter"},
    {SAPPS_KEY(dm, actuator_coupling), open(0, 1), "", "zonal: influence of an actuator at the neighbouring actuator"},
    {SAPPS_KEY(dm, actuator_stroke), open_closed(0, 1e-4), "", "zonal: surface per unit actuator command, m"},
    {SAPPS_KEY(dm, lag_time_constant), closed(0, 1), "", "zonal: first-order lag time constant, s; 0 = none"},

    // [action]
    {SAPPS_KEY(action, bound), open_closed(0, 1000), "", "the action Box is [−bound, bound]^dim"},
    {SAPPS_KEY(action, out_of_range), {}, "clip|error", "actions outside the Box: clip them, or throw naming index and value"},

    // [fiber]
    {SAPPS_KEY(fiber, type), {}, "step_index|single_mode", "step_index: LP modes of a step-index fibre, coupling summed over all guided modes; single_mode: one Gaussian mode"},
    {SAPPS_KEY(fiber, core_radius), open_closed(0, 1e-3), "", "step_index: core radius a, m"},
    {SAPPS_KEY(fiber, numerical_aperture), open(0, 1), "", "fibre NA (also sets the automatic focal length)"},
    {SAPPS_KEY(fiber, length), closed(0, 1e6), "", "fibre length, m (only enters the modes' phases)"},
    {SAPPS_KEY(fiber, focal_length), at_least(0), "", "focal length in front of the fibre, m; 0 = auto, D/(2·NA)"},
    {SAPPS_KEY(fiber, mode_field_radius), at_least(0), "", "single_mode: 1/e² field radius of the mode, m; 0 = auto, matched to the unaberrated focal spot"},
    {SAPPS_KEY(fiber, focal_pixels), closed(8, 4096), "", "fibre focal-plane grid pixels per axis"},
    {SAPPS_KEY(fiber, focal_extent), open_closed(0, 1e-2), "", "fibre focal-plane grid side length, m"},

    // [detector]
    {SAPPS_KEY(detector, type), {}, "point|pixel", "point: intensity at pixel centres × pixel area (reference); pixel: integrated over each pixel"},
    {SAPPS_KEY(detector, pixels), closed(2, 64), "", "detector pixels per axis (the observation has pixels² values)"},
    {SAPPS_KEY(detector, extent), open_closed(0, 1e-2), "", "detector side length, m"},
    {SAPPS_KEY(detector, subsamples), closed(1, 64), "", "pixel: point samples per pixel per axis"},
    {SAPPS_KEY(detector, shot_noise), {}, "", "pixel: Poisson photon noise on the frame"},
    {SAPPS_KEY(detector, photons), open_closed(0, 1e20), "", "expected photo-electrons of the whole unit-power beam per frame (shot noise)"},
    {SAPPS_KEY(detector, read_noise), closed(0, 1e6), "", "read noise, electrons rms per pixel"},

    // [observation]
    {SAPPS_KEY(observation, dtype), {}, "float16|float32|float64", "observation element type (float16 = the reference's rounding)"},
    {SAPPS_KEY(observation, max), at_least(0), "", "upper bound of the observation Box; 0 = auto, the unaberrated peak sample"},

    // [reward]
    {SAPPS_KEY(reward, coupling_weight), closed(0, 1000), "", "weight of the normalised fibre coupling"},
    {SAPPS_KEY(reward, coupling_normaliser), at_least(0), "", "coupling is divided by it; 0 = auto, the system's own unaberrated coupling"},
    {SAPPS_KEY(reward, tilt_weight), closed(0, 1000), "", "weight of the tip-tilt error of the detector image (subtracted)"},
    {SAPPS_KEY(reward, tilt_edge_width), closed(1, 32), "", "columns / rows at each edge compared by the tip-tilt error"},
    {SAPPS_KEY(reward, ssim_weight), closed(0, 1000), "", "weight of the SSIM of the image against the unaberrated one"},
    {SAPPS_KEY(reward, strehl_weight), closed(0, 1000), "", "weight of the Strehl ratio"},
    {SAPPS_KEY(reward, threshold_enabled), {}, "", "replace rewards below reward.threshold by −1"},
    {SAPPS_KEY(reward, threshold), any_value(), "", "threshold of reward.threshold_enabled"},

    // [episode]
    {SAPPS_KEY(episode, steps), closed(1, 1000000), "", "steps per episode (truncation)"},
    {SAPPS_KEY(episode, flat_mirror_at_reset), {}, "", "flatten the DM at every reset (false: it keeps the last action's shape)"},

    // [shack_hartmann]
    {SAPPS_KEY(shack_hartmann, lenslets), closed(2, 256), "", "lenslets across the pupil"},
    {SAPPS_KEY(shack_hartmann, f_number), open_closed(0, 1000), "", "lenslet focal length / lenslet pitch"},
    {SAPPS_KEY(shack_hartmann, photon_noise), {}, "", "Poisson photon noise on the SH camera"},
    {SAPPS_KEY(shack_hartmann, star_magnitude), closed(-30, 30), "", "guide star magnitude: 3.9e10·10^(−m/2.5) photons/s over the pupil"},
    {SAPPS_KEY(shack_hartmann, gain), closed(0, 2), "", "integrator gain"},
    {SAPPS_KEY(shack_hartmann, leakage), closed(0, 1), "", "integrator leakage: a ← (1 − leakage)·a − gain·R·s"},
    {SAPPS_KEY(shack_hartmann, iterations), closed(1, 1000), "", "loop iterations per env step (on a frozen screen)"},
    {SAPPS_KEY(shack_hartmann, calibration), {}, "reference|corrected", "interaction matrix: reference = 2× the derivative (as the thesis code), corrected = the derivative"},
    {SAPPS_KEY(shack_hartmann, rcond), open_closed(0, 1), "", "Tikhonov regularisation of the reconstructor, relative to the largest singular value"},

    // [spgd]
    {SAPPS_KEY(spgd, gain), open_closed(0, 1e6), "", "SPGD gain"},
    {SAPPS_KEY(spgd, perturbation), open_closed(0, 100), "", "SPGD perturbation amplitude, action units"},
    {SAPPS_KEY(spgd, iterations), closed(1, 1000), "", "SPGD iterations per env step"},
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
    case 2: return Kind::integer;
    case 3: return Kind::real;
    default: return k.choices.empty() ? Kind::text : Kind::choice;
  }
}

const char* kind_name(Kind kind) {
  switch (kind) {
    case Kind::boolean: return "bool";
    case Kind::integer: return "int";
    case Kind::real: return "float";
    case Kind::choice: return "enum";
    case Kind::text: return "string";
  }
  return "?";
}

// What a value of this kind must look like, for "expected ..." messages.
std::string expected_phrase(Kind kind) {
  switch (kind) {
    case Kind::boolean: return "a boolean (true or false)";
    case Kind::integer: return "an integer";
    case Kind::real: return "a float (an integer is accepted)";
    case Kind::choice: return "a string";
    case Kind::text: return "a string";
  }
  return "?";
}

// Shortest decimal text that reads back as the same double, exponent without '+' and leading zeros
// ("1e-4", "5.25e-5", "0.1", "240").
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

// A TOML float literal: like format_number but always recognisably a float ("10.0", not "10").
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

// The allowed values in words: "> 0", "in [16, 2048] and even", "one of a|b|c".
std::string describe_allowed(const KeySpec& k) {
  const Kind kind = kind_of(k);
  if (kind == Kind::boolean) return "true or false";
  if (kind == Kind::text) return "any string";
  if (kind == Kind::choice) return "one of " + std::string(k.choices);
  const Limits& l = k.limits;
  auto num = [&](double v) { return kind == Kind::integer ? std::to_string((long long)v) : format_number(v); };
  std::string s;
  const bool has_lo = std::isfinite(l.lo), has_hi = std::isfinite(l.hi);
  if (has_lo && has_hi) {
    s = std::string("in ") + (l.lo_open ? "(" : "[") + num(l.lo) + ", " + num(l.hi) +
        (l.hi_open ? ")" : "]");
  } else if (has_lo) {
    s = (l.lo_open ? "> " : ">= ") + num(l.lo);
  } else if (has_hi) {
    s = (l.hi_open ? "< " : "<= ") + num(l.hi);
  } else {
    s = "any finite value";
  }
  if (l.even) s += " and even";
  return s;
}

// ---------------------------------------------------------------------------------------------------
// Registry look-up and suggestions
// ---------------------------------------------------------------------------------------------------

const KeySpec* find_key(std::string_view name) {
  for (const KeySpec& k : kKeys)
    if (k.name == name) return &k;
  return nullptr;
}

std::string_view section_of(std::string_view key) { return key.substr(0, key.find('.')); }
std::string_view leaf_of(std::string_view key) {
  const auto dot = key.rfind('.');
  return dot == std::string_view::npos ? key : key.substr(dot + 1);
}

bool is_section(std::string_view name) {
  for (const KeySpec& k : kKeys)
    if (section_of(k.name) == name) return true;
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

// "unknown key; did you mean X?" with X the closest registry key by edit distance if it is near
// enough, otherwise a key with the same name in another section (sim.r0 → atmosphere.r0).
[[noreturn]] void throw_unknown_key(const std::string& key, const std::string& where) {
  const KeySpec* best = nullptr;
  std::size_t best_d = std::numeric_limits<std::size_t>::max();
  for (const KeySpec& k : kKeys) {
    const std::size_t d = edit_distance(key, k.name);
    if (d < best_d) best_d = d, best = &k;
  }
  if (best_d > std::max<std::size_t>(3, key.size() / 3)) {
    best = nullptr;
    for (const KeySpec& k : kKeys)
      if (!best && leaf_of(k.name) == leaf_of(key)) best = &k;
  }
  std::string msg = "unknown key";
  if (best) {
    msg += "; did you mean " + std::string(best->name) + "?";
  } else if (is_section(section_of(key))) {
    msg += "; the keys of [" + std::string(section_of(key)) + "] are:";
    for (const KeySpec& k : kKeys)
      if (section_of(k.name) == section_of(key)) msg += " " + std::string(leaf_of(k.name));
  } else {
    msg += "; the sections are:";
    std::string_view last;
    for (const KeySpec& k : kKeys)
      if (section_of(k.name) != last) last = section_of(k.name), msg += " [" + std::string(last) + "]";
  }
  throw ConfigError(key, msg + where);
}

const KeySpec& require_key(const std::string& key, const std::string& where = "") {
  const KeySpec* k = find_key(key);
  if (!k) throw_unknown_key(key, where);
  return *k;
}

// ---------------------------------------------------------------------------------------------------
// Checking and assigning one value
// ---------------------------------------------------------------------------------------------------

// A parsed value before it is checked against its key.
using Value = std::variant<bool, long long, double, std::string>;

const char* value_kind_name(const Value& v) {
  switch (v.index()) {
    case 0: return "a boolean";
    case 1: return "an integer";
    case 2: return "a float";
    default: return "a string";
  }
}

// Empty if v is allowed, else the reason ("must be > 0, got -1").
std::string numeric_violation(const KeySpec& k, double v, const std::string& shown) {
  const Limits& l = k.limits;
  const bool ok = std::isfinite(v) && (l.lo_open ? v > l.lo : v >= l.lo) && (l.hi_open ? v < l.hi : v <= l.hi) &&
                  (!l.even || std::fmod(v, 2.0) == 0.0);
  if (ok) return "";
  return "must be " + describe_allowed(k) + ", got " + shown;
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
void assign(AoConfig& config, const KeySpec& k, const Value& v, const std::string& where) {
  const std::string key(k.name);
  const Kind kind = kind_of(k);
  auto wrong_type = [&]() -> ConfigError {
    return ConfigError(key, "expected " + expected_phrase(kind) + ", got " + value_kind_name(v) + where);
  };
  switch (kind) {
    case Kind::boolean: {
      if (!std::holds_alternative<bool>(v)) throw wrong_type();
      std::get<FieldRef<bool>>(k.field)(config) = std::get<bool>(v);
      return;
    }
    case Kind::integer: {
      if (!std::holds_alternative<long long>(v)) throw wrong_type();
      const long long x = std::get<long long>(v);
      const std::string bad = numeric_violation(k, double(x), std::to_string(x));
      if (!bad.empty()) throw ConfigError(key, bad + where);
      if (auto* f = std::get_if<FieldRef<int>>(&k.field)) {
        (*f)(config) = int(x);  // in range, so it fits: every int key has finite limits within int
      } else {
        std::get<FieldRef<long long>>(k.field)(config) = x;
      }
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
      std::get<FieldRef<double>>(k.field)(config) = x;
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
      std::get<FieldRef<std::string>>(k.field)(config) = s;
      return;
    }
  }
}

// The stored value of a key as a Value (reading through the accessor; it does not modify config).
Value read(const AoConfig& config, const KeySpec& k) {
  AoConfig& c = const_cast<AoConfig&>(config);  // the accessors take a mutable reference; we only read
  return std::visit([&](auto f) -> Value {
    using T = std::remove_reference_t<decltype(f(c))>;
    if constexpr (std::is_same_v<T, int>) {
      return static_cast<long long>(f(c));
    } else {
      return f(c);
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

// Parses override text per the key's kind; nullopt-like failure is reported as a ConfigError.
Value parse_text(const KeySpec& k, std::string text, const std::string& where) {
  const std::string key(k.name);
  const Kind kind = kind_of(k);
  if (kind == Kind::choice || kind == Kind::text) {
    if (text.size() >= 2 && (text.front() == '"' || text.front() == '\'') && text.back() == text.front())
      text = text.substr(1, text.size() - 2);
    return text;
  }
  if (kind == Kind::boolean) {
    if (text == "true") return true;
    if (text == "false") return false;
    throw ConfigError(key, "expected " + expected_phrase(kind) + ", got '" + text + "'" + where);
  }
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (first != last && *first == '+') ++first;  // from_chars does not take a leading '+'
  if (kind == Kind::integer) {
    long long x = 0;
    const auto res = std::from_chars(first, last, x);
    if (first != last && res.ec == std::errc() && res.ptr == last) return x;
    if (res.ec == std::errc::result_out_of_range)
      throw ConfigError(key, "integer '" + text + "' is too large" + where);
    throw ConfigError(key, "expected " + expected_phrase(kind) + ", got '" + text + "'" + where);
  }
  double x = 0;
  const auto res = std::from_chars(first, last, x);
  if (first != last && res.ec == std::errc() && res.ptr == last) return x;
  throw ConfigError(key, "expected " + expected_phrase(kind) + ", got '" + text + "'" + where);
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

// ---------------------------------------------------------------------------------------------------
// TOML input
// ---------------------------------------------------------------------------------------------------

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

// key_at: where the key is written (for unknown keys); the value's own location is used for the rest.
void apply_toml_value(AoConfig& config, const std::string& key, const toml::source_region& key_at,
                      const toml::node& node, const std::string& file) {
  const KeySpec& k = require_key(key, located(file, key_at));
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
    throw ConfigError(key, "expected " + expected_phrase(kind_of(k)) + ", got " + toml_type_name(node) + where);
  }
  assign(config, k, v, where);
}

void apply_toml_file(AoConfig& config, const std::string& file) {
  toml::table root;
  try {
    root = toml::parse_file(file);
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    throw ConfigError(file, "malformed TOML at line " + std::to_string(b.line) + ", column " +
                                std::to_string(b.column) + ": " + std::string(e.description()));
  }
  for (const auto& [section_key, section_node] : root) {
    const std::string section(section_key.str());
    const auto* table = section_node.as_table();
    if (!table) {
      const std::string where = located(file, section_key.source());
      if (is_section(section)) throw ConfigError(section, "is a section: write its keys under [" + section + "]" + where);
      if (find_key(section))
        throw ConfigError(section, "write it as " + std::string(leaf_of(section)) + " = ... under [" +
                                       std::string(section_of(section)) + "]" + where);
      throw_unknown_key(section, where);
    }
    for (const auto& [name, node] : *table)
      apply_toml_value(config, section + "." + std::string(name.str()), name.source(), node, file);
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------------
// Public API
// ---------------------------------------------------------------------------------------------------

std::vector<std::string> ao_config_presets(const std::string& config_dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(config_dir, ec))
    if (entry.is_regular_file(ec) && entry.path().extension() == ".toml") names.push_back(entry.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

AoConfig load_ao_config(const std::string& name_or_file, const std::vector<std::string>& overrides,
                        const std::string& config_dir) {
  AoConfig config;
  if (!name_or_file.empty()) {
    const bool is_path = name_or_file.find('/') != std::string::npos ||
                         (name_or_file.size() > 5 && name_or_file.ends_with(".toml"));
    std::string file = name_or_file;
    if (!is_path) {
      file = (std::filesystem::path(config_dir) / (name_or_file + ".toml")).string();
      if (!std::filesystem::is_regular_file(file)) {
        std::string list;
        for (const std::string& p : ao_config_presets(config_dir)) list += (list.empty() ? "" : ", ") + p;
        throw ConfigError(name_or_file, "unknown preset; available presets: " + (list.empty() ? "(none)" : list) +
                                            " (the .toml files in " + config_dir + ")");
      }
    } else if (!std::filesystem::is_regular_file(file)) {
      throw ConfigError(file, "no such config file");
    }
    apply_toml_file(config, file);
  }
  for (const std::string& o : overrides) apply_override(config, o);
  validate_ao_config(config);
  return config;
}

void apply_override(AoConfig& config, const std::string& assignment) {
  const auto eq = assignment.find('=');
  const std::string where = " (in override '" + assignment + "')";
  if (eq == std::string::npos)
    throw ConfigError(trim(assignment), "malformed override: expected section.name=value" + where);
  const std::string key = trim(assignment.substr(0, eq));
  if (key.empty()) throw ConfigError(key, "malformed override: no key before '='" + where);
  const KeySpec& k = require_key(key, where);
  assign(config, k, parse_text(k, trim(assignment.substr(eq + 1)), where), where);
}

void apply_ao_config_value(AoConfig& config, const std::string& key, const AoConfigValue& value,
                           const std::string& where) {
  assign(config, require_key(key, where), value, where);
}

void validate_ao_config(const AoConfig& config) {
  // Every key against its own range (a struct filled in code bypasses the checks of assign()).
  AoConfig scratch;
  for (const KeySpec& k : kKeys) assign(scratch, k, read(config, k), "");

  // Cross-key checks: only what the physics or the arithmetic really needs.
  const auto& r = config.reward;
  if (r.tilt_weight != 0 && 2 * r.tilt_edge_width > config.detector.pixels)
    throw ConfigError("reward.tilt_edge_width",
                      "the two edge bands must not overlap: 2·" + std::to_string(r.tilt_edge_width) +
                          " > detector.pixels = " + std::to_string(config.detector.pixels) +
                          " (or set reward.tilt_weight = 0)");
  if (config.dm.type == "modal" && config.dm.normalisation == "reference_std" && config.dm.piston_weight == 0)
    throw ConfigError("dm.piston_weight",
                      "must be > 0 with dm.normalisation = reference_std: a zero action would give a zero "
                      "surface, whose std cannot be rescaled");
  constexpr double kFloat16Max = 65504.0;
  if (config.observation.dtype == "float16" && config.observation.max > kFloat16Max)
    throw ConfigError("observation.max", "must be <= 65504 (the largest float16) with observation.dtype = float16, got " +
                                             format_number(config.observation.max));
}

std::string ao_config_to_toml(const AoConfig& config) {
  std::ostringstream out;
  out << "# WSL-AO environment configuration, every key (written by sapps::ao_config_to_toml).\n";
  std::string_view section;
  for (const KeySpec& k : kKeys) {
    if (section_of(k.name) != section) {
      section = section_of(k.name);
      out << "\n[" << section << "]\n";
    }
    out << leaf_of(k.name) << " = " << value_text(read(config, k), true) << "\n";
  }
  return out.str();
}

std::string ao_config_value_string(const AoConfig& config, const std::string& key) {
  return value_text(read(config, require_key(key)), false);
}

std::vector<std::string> ao_config_keys() {
  std::vector<std::string> keys;
  for (const KeySpec& k : kKeys) keys.emplace_back(k.name);
  return keys;
}

std::vector<std::string> ao_config_differences(const AoConfig& a, const AoConfig& b) {
  std::vector<std::string> keys;
  for (const KeySpec& k : kKeys)
    if (read(a, k) != read(b, k)) keys.emplace_back(k.name);
  return keys;
}

std::string ao_config_reference_markdown() {
  auto md = [](std::string s) {  // a table cell: '|' would end the cell
    std::string out;
    for (char ch : s) out += ch == '|' ? std::string("\\|") : std::string(1, ch);
    return out;
  };
  const AoConfig defaults;
  std::ostringstream out;
  out << "# WSL-AO environment configuration keys\n\n"
         "<!-- Generated by sapps::ao_config_reference_markdown() from the registry in envs/ao_config_io.cpp.\n"
         "     Do not edit by hand: run `SAPPS_REGENERATE_DOCS=1 <build>/tests/test_config` to rewrite it. -->\n\n"
         "A configuration is a preset (`configs/thesis.toml`: the thesis's reference environment; "
         "`configs/physical.toml`: its oddities fixed) or any `.toml` file, followed by overrides "
         "`section.name=value` applied in order. A file writes `name = value` under `[section]`; keys it "
         "leaves out keep the defaults below (the defaults of `AoConfig` in `envs/ao_config.hpp`). Every key "
         "is checked: unknown keys, wrong types and values outside the allowed range are errors naming the key. "
         "An integer is accepted for a float.\n\n"
         "Zero means automatic for `fiber.focal_length` (D/(2·NA)), `fiber.mode_field_radius` (matched to the "
         "unaberrated focal spot), `observation.max` (the unaberrated peak sample) and "
         "`reward.coupling_normaliser` (the system's own unaberrated coupling).\n\n"
         "Cross-key checks: with `reward.tilt_weight` != 0, 2·`reward.tilt_edge_width` <= `detector.pixels`; "
         "with a modal DM and `dm.normalisation = reference_std`, `dm.piston_weight` > 0; with "
         "`observation.dtype = float16`, `observation.max` <= 65504.\n";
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
