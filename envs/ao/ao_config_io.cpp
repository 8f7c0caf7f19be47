// Reading, checking, writing and documenting AoConfig: its registry of keys (core/config_registry.hpp
// does the rest), the preset rule and the cross-key checks.
#include "envs/ao/ao_config_io.hpp"

#include <algorithm>
#include <filesystem>
#include <sstream>

#include "core/config_registry.hpp"
#include "core/error.hpp"
#include "core/file_probe.hpp"
#include "core/preset_file.hpp"

namespace sapps {
namespace {

using namespace limits;
using config_detail::format_number;

#define KEY(section, member, ...) config_key<AoConfig>(SAPPS_CONFIG_KEY(AoConfig, section, member), __VA_ARGS__)

// ---------------------------------------------------------------------------------------------------
// THE REGISTRY: every key of AoConfig, in struct order. Ranges are physical sanity bounds; "0 = auto"
// keys have a ">= 0" range. Defaults are not repeated here: they are read from AoConfig{}.
// ---------------------------------------------------------------------------------------------------
std::vector<ConfigKey<AoConfig>> ao_keys() {
  return {
    // [sim]
    KEY(sim, precision, {}, "float64|float32", "arithmetic of the simulation: float64 reproduces the reference, float32 is the fast path"),
    KEY(sim, seed, at_least(0), "", "base seed; env i of a vector env uses RNG stream i"),
    KEY(sim, pupil_pixels, even_in(16, 2048), "", "pupil grid pixels per axis (the grid spans the telescope diameter)"),
    KEY(sim, telescope_diameter, open_closed(0, 50), "", "telescope / pupil diameter D, m"),
    KEY(sim, wavelength, closed(1e-7, 2e-5), "", "operating wavelength of everything simulated (atmosphere, DM, fibre, detector), m"),
    KEY(sim, science_wavelength, closed(1e-7, 2e-5), "", "science wavelength: DM scale c_mult·λ_sci and Strehl, m"),

    // [atmosphere]
    KEY(atmosphere, enabled, {}, "", "false = no turbulence (flat incoming wavefront)"),
    KEY(atmosphere, mode, {}, "quasi_static|semi_dynamic|dynamic|pass", "quasi_static: one frozen screen per env; semi_dynamic: screen regenerated at reset; dynamic: frozen flow at atmosphere.velocity; pass: frozen flow seen from a LEO satellite's pass ([pass])"),
    KEY(atmosphere, r0, greater_than(0), "", "Fried parameter at atmosphere.r0_wavelength, m"),
    KEY(atmosphere, r0_wavelength, closed(1e-7, 2e-5), "", "wavelength at which r0 is quoted, m (r0 scales as λ^(6/5))"),
    KEY(atmosphere, outer_scale, greater_than(0), "", "von Kármán outer scale L0, m"),
    KEY(atmosphere, velocity, closed(0, 500), "", "wind speed in dynamic mode, m/s (the reference's flow: the phase pattern moves towards −x of the pupil grid; atmosphere.wind_direction turns it)"),
    KEY(atmosphere, time_step, open_closed(0, 1), "", "simulated time per env step Δt, s"),
    KEY(atmosphere, screen_file, {}, "", "initial screen from a .npy file (radians at sim.wavelength, pupil_pixels²); empty = random screen"),
    KEY(atmosphere, shift_interpolation, {}, "spline5|cubic|linear", "sub-pixel shift of the moving screen: spline5 = the reference's quintic B-spline, cubic, linear"),
    KEY(atmosphere, static_oversampling, closed(1, 64), "", "low-frequency refinement factor of the initial screen's spectrum (1 = none)"),
    KEY(atmosphere, screens, {}, "per_env|shared", "per_env: env i draws its screens from its own random stream (the reference: independent screens); shared: every env (of one seed) draws the same screens, one turbulence profile for all"),
    KEY(atmosphere, layers, closed(1, 16), "", "frozen-flow layers (dynamic, pass): 1 = the reference's one layer; more = octave bins of the Hufnagel–Valley profile up to 30 km, each its share of Cn², summing to atmosphere.r0"),
    KEY(atmosphere, wind_profile, {}, "constant|bufton", "constant: every layer at atmosphere.velocity; bufton: each layer at its Cn²-weighted Bufton speed (keeps the Greenwood frequency)"),
    KEY(atmosphere, wind_direction, closed(-360, 360), "", "deg: the ground layer's flow turned from the reference's (0: the phase pattern moves towards −x of the pupil grid) by this angle, from +x towards +y (the grid's rows); not 0: the layered atmosphere (optics/layered_atmosphere.hpp)"),
    KEY(atmosphere, wind_shear, closed(-180, 180), "", "deg per km of altitude: a layer at altitude h is turned by atmosphere.wind_direction + wind_shear·h (the wind turns with height)"),
    KEY(atmosphere, zenith_angle, closed(0, 89), "", "deg; r0 = atmosphere.r0 · cos(ζ)^(3/5) (atmosphere.r0 is the zenith value); mode pass uses the pass's own"),
    KEY(atmosphere, hv_ground, closed(0, 1e-10), "", "Hufnagel–Valley ground strength A, m^(-2/3) (HV 5/7: 1.7e-14); shapes the layers' shares"),
    KEY(atmosphere, hv_wind_rms, closed(0, 200), "", "Hufnagel–Valley rms wind w, m/s (HV 5/7: 21)"),
    KEY(atmosphere, bufton_ground, closed(0, 200), "", "Bufton wind at the ground, m/s"),
    KEY(atmosphere, bufton_peak, closed(0, 200), "", "Bufton jet stream above the ground wind, m/s"),
    KEY(atmosphere, bufton_peak_altitude, closed(0, 30000), "", "Bufton jet altitude, m"),
    KEY(atmosphere, bufton_peak_width, open_closed(0, 30000), "", "Bufton jet width, m"),
    KEY(atmosphere, stencil_extra_pixel_p, closed(0.001, 1), "", "extrusion stencil: the extra pixel of each row lies a geometric(p) number of pixels from the edge; 0.5 is the reference (its screens lose large-scale x structure, D_x(120 px) about 17% low); 0.05 restores the statistics"),

    // [dm]
    KEY(dm, type, {}, "modal|zonal", "deformable mirror: modal (a mode basis) or zonal (actuators with Gaussian influence)"),
    KEY(dm, basis, {}, "zernike|disk_harmonic", "modal mode basis (each mode divided by its peak-to-peak on the grid)"),
    KEY(dm, num_modes, closed(2, 1000), "", "modal: modes in the basis (Zernike: Noll 1..num_modes); the first, piston, is fixed at dm.piston_weight, the others are the action"),
    KEY(dm, normalisation, {}, "reference_std|stroke", "reference_std: surface rescaled to std c_mult·λ_sci over the full grid; stroke: physical stroke, no rescaling"),
    KEY(dm, c_mult, open_closed(0, 10), "", "reference_std: surface std over the full grid = c_mult·sim.science_wavelength"),
    KEY(dm, piston_weight, closed(0, 10), "", "fixed piston coefficient (reference c_mode1); 0 = no piston"),
    KEY(dm, c_rand, open_closed(0, 100), "", "action divisors are radial order + (c_rand − 1): w = [1,1,2,2,2,3,3,3,3] for 1"),
    KEY(dm, stroke, open_closed(0, 1e-4), "", "stroke: |action| = 1 moves a mode coefficient by this much surface, m"),
    KEY(dm, actuators_across, closed(2, 128), "", "zonal: actuators across the pupil diameter"),
    KEY(dm, actuator_coupling, open(0, 1), "", "zonal: influence of an actuator at the neighbouring actuator"),
    KEY(dm, actuator_stroke, open_closed(0, 1e-4), "", "zonal: surface per unit actuator command, m"),
    KEY(dm, lag_time_constant, closed(0, 1), "", "the mirror's first-order lag time constant (modal or zonal), s; 0 = it follows each command at once (the reference)"),

    // [action]
    KEY(action, bound, open_closed(0, 1000), "", "the action Box is [−bound, bound]^dim"),
    KEY(action, out_of_range, {}, "clip|error", "actions outside the Box: clip them, or throw naming index and value"),

    // [fiber]
    KEY(fiber, type, {}, "step_index|single_mode", "step_index: LP modes of a step-index fibre, coupling summed over all guided modes; single_mode: one Gaussian mode"),
    KEY(fiber, core_radius, open_closed(0, 1e-3), "", "step_index: core radius a, m"),
    KEY(fiber, numerical_aperture, open(0, 1), "", "fibre NA (also sets the automatic focal length)"),
    KEY(fiber, length, closed(0, 1e6), "", "fibre length, m (only enters the modes' phases)"),
    KEY(fiber, focal_length, at_least(0), "", "focal length in front of the fibre, m; 0 = auto, D/(2·NA)"),
    KEY(fiber, mode_field_radius, at_least(0), "", "single_mode: 1/e² field radius of the mode, m; 0 = auto, matched to the unaberrated focal spot"),
    KEY(fiber, focal_pixels, closed(8, 4096), "", "fibre focal-plane grid pixels per axis"),
    KEY(fiber, focal_extent, open_closed(0, 1e-2), "", "fibre focal-plane grid side length, m"),

    // [detector]
    KEY(detector, type, {}, "point|pixel", "point: intensity at pixel centres × pixel area (reference); pixel: integrated over each pixel"),
    KEY(detector, pixels, closed(2, 64), "", "detector pixels per axis (the observation has pixels² values)"),
    KEY(detector, extent, open_closed(0, 1e-2), "", "detector side length, m"),
    KEY(detector, subsamples, closed(1, 64), "", "pixel: point samples per pixel per axis"),
    KEY(detector, shot_noise, {}, "", "pixel: Poisson photon noise on the frame"),
    KEY(detector, photons, open_closed(0, 1e20), "", "expected photo-electrons of the whole unit-power beam per frame (shot noise)"),
    KEY(detector, read_noise, closed(0, 1e6), "", "read noise, electrons rms per pixel"),

    // [observation]
    KEY(observation, dtype, {}, "float16|float32|float64", "observation element type (float16 = the reference's rounding)"),
    KEY(observation, max, at_least(0), "", "upper bound of the observation Box; 0 = auto, the unaberrated peak sample"),

    // [reward]
    KEY(reward, coupling_weight, closed(0, 1000), "", "weight of the normalised fibre coupling"),
    KEY(reward, coupling_normaliser, at_least(0), "", "coupling is divided by it; 0 = auto, the system's own unaberrated coupling"),
    KEY(reward, tilt_weight, closed(0, 1000), "", "weight of the tip-tilt error of the detector image (subtracted)"),
    KEY(reward, tilt_edge_width, closed(1, 32), "", "columns / rows at each edge compared by the tip-tilt error"),
    KEY(reward, ssim_weight, closed(0, 1000), "", "weight of the SSIM of the image against the unaberrated one"),
    KEY(reward, strehl_weight, closed(0, 1000), "", "weight of the Strehl ratio"),
    KEY(reward, threshold_enabled, {}, "", "replace rewards below reward.threshold by −1"),
    KEY(reward, threshold, any_value(), "", "threshold of reward.threshold_enabled"),

    // [pass]
    KEY(pass, altitude, closed(100e3, 5000e3), "", "atmosphere.mode = pass: circular orbit altitude, m"),
    KEY(pass, max_elevation, open_closed(0, 90), "", "elevation at closest approach, deg"),
    KEY(pass, min_elevation, closed(0, 89), "", "the pass runs above this elevation, deg; < pass.max_elevation"),
    KEY(pass, windows, closed(1, 100000), "", "the pass is cut into this many windows; env i's e-th episode after a seeded reset flies window (i + e) mod windows"),
    KEY(pass, track_direction, closed(-360, 360), "", "deg, as atmosphere.wind_direction: the way the line of sight's sweep moves the layers across the pupil; each layer's apparent wind is its own wind plus the sweep, as vectors (0 with no wind turn: the speeds add)"),

    // [episode]
    KEY(episode, steps, closed(1, 1000000), "", "steps per episode (truncation)"),
    KEY(episode, flat_mirror_at_reset, {}, "", "flatten the DM at every reset (false: an unseeded reset keeps the last action's shape; a seeded one always starts flat)"),

    // [shack_hartmann]
    KEY(shack_hartmann, lenslets, closed(2, 256), "", "lenslets across the pupil"),
    KEY(shack_hartmann, f_number, open_closed(0, 1000), "", "lenslet focal length / lenslet pitch"),
    KEY(shack_hartmann, photon_noise, {}, "", "Poisson photon noise on the SH camera"),
    KEY(shack_hartmann, star_magnitude, closed(-30, 30), "", "guide star magnitude: 3.9e10·10^(−m/2.5) photons/s over the pupil"),
    KEY(shack_hartmann, gain, closed(0, 2), "", "integrator gain"),
    KEY(shack_hartmann, leakage, closed(0, 1), "", "integrator leakage: a ← (1 − leakage)·a − gain·R·s"),
    KEY(shack_hartmann, iterations, closed(1, 1000), "", "loop iterations per env step (on a frozen screen)"),
    KEY(shack_hartmann, calibration, {}, "reference|corrected", "interaction matrix: reference = 2× the derivative (as the thesis code), corrected = the derivative"),
    KEY(shack_hartmann, rcond, open_closed(0, 1), "", "Tikhonov regularisation of the reconstructor, relative to the largest singular value"),
    KEY(shack_hartmann, optics, {}, "reference|per_lenslet", "spot formation: reference = the lenslet array on the whole pupil and one Fresnel FFT propagation, light spilling between cells (HCIPy's; float64, about 10x slower); per_lenslet = each cell's Fraunhofer spot on its own pixels"),

    // [spgd]
    KEY(spgd, gain, open_closed(0, 1e6), "", "SPGD gain"),
    KEY(spgd, perturbation, open_closed(0, 100), "", "SPGD perturbation amplitude, action units"),
    KEY(spgd, iterations, closed(1, 1000), "", "SPGD iterations per env step"),
  };
}

#undef KEY

}  // namespace

const ConfigRegistry<AoConfig>& ao_config_registry() {
  static const ConfigRegistry<AoConfig> registry(ao_keys());
  return registry;
}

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
    const std::string file = preset_file(name_or_file, config_dir);
    if (!names_regular_file(file)) {
      if (is_config_path(name_or_file)) throw ConfigError(file, "no such config file");
      std::string list;
      for (const std::string& p : ao_config_presets(config_dir)) list += (list.empty() ? "" : ", ") + p;
      throw ConfigError(name_or_file, "unknown preset; available presets: " + (list.empty() ? "(none)" : list) +
                                          " (the .toml files in " + config_dir + ")");
    }
    ao_config_registry().apply_file(config, file);
  }
  for (const std::string& o : overrides) apply_override(config, o);
  validate_ao_config(config);
  return config;
}

void apply_override(AoConfig& config, const std::string& assignment) {
  ao_config_registry().apply_override(config, assignment);
}

void apply_ao_config_value(AoConfig& config, const std::string& key, const AoConfigValue& value,
                           const std::string& where) {
  ao_config_registry().set(config, key, value, where);
}

void validate_ao_config(const AoConfig& config) {
  ao_config_registry().check_ranges(config);

  // Cross-key checks: only what the physics or the arithmetic really needs.
  const auto& a = config.atmosphere;
  const bool layered = layered_atmosphere(a);
  if (layered && a.enabled && a.mode != "dynamic" && a.mode != "pass")
    throw ConfigError(a.layers > 1                    ? "atmosphere.layers"
                      : a.wind_profile != "constant" ? "atmosphere.wind_profile"
                      : a.wind_direction != 0        ? "atmosphere.wind_direction"
                                                     : "atmosphere.wind_shear",
                      "several layers, a wind profile or a wind direction need atmosphere.mode = dynamic or pass (a frozen "
                      "screen does not flow)");
  if (layered && a.enabled && !a.screen_file.empty())
    throw ConfigError("atmosphere.screen_file", "a fixed screen replaces the one layer of the reference; it cannot with "
                                                "atmosphere.layers > 1, a wind profile or a pass");
  if (a.mode == "pass" && !(config.pass.min_elevation < config.pass.max_elevation))
    throw ConfigError("pass.min_elevation", "must be < pass.max_elevation");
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
  return "# WSL-AO environment configuration, every key (written by sapps::ao_config_to_toml).\n" +
         ao_config_registry().to_toml(config);
}

std::string ao_config_value_string(const AoConfig& config, const std::string& key) {
  return ao_config_registry().value_string(config, key);
}

std::vector<std::string> ao_config_keys() { return ao_config_registry().names(); }

std::vector<std::string> ao_config_differences(const AoConfig& a, const AoConfig& b) {
  return ao_config_registry().differences(a, b);
}

std::string ao_config_reference_markdown() {
  std::ostringstream out;
  out << "# WSL-AO environment configuration keys\n\n"
         "<!-- Generated by sapps::ao_config_reference_markdown() from the registry in envs/ao/ao_config_io.cpp.\n"
         "     Do not edit by hand: run `SAPPS_REGENERATE_DOCS=1 <build>/tests/test_envs` to rewrite it. -->\n\n"
         "A configuration is a preset (`configs/thesis.toml`: the thesis's reference environment; "
         "`configs/physical.toml`: its oddities fixed) or any `.toml` file, followed by overrides "
         "`section.name=value` applied in order. A file writes `name = value` under `[section]`; keys it "
         "leaves out keep the defaults below (the defaults of `AoConfig` in `envs/ao/ao_config.hpp`). Every key "
         "is checked: unknown keys, wrong types and values outside the allowed range are errors naming the key. "
         "An integer is accepted for a float.\n\n"
         "Zero means automatic for `fiber.focal_length` (D/(2·NA)), `fiber.mode_field_radius` (matched to the "
         "unaberrated focal spot), `observation.max` (the unaberrated peak sample) and "
         "`reward.coupling_normaliser` (the system's own unaberrated coupling).\n\n"
         "Cross-key checks: with `reward.tilt_weight` != 0, 2·`reward.tilt_edge_width` <= `detector.pixels`; "
         "with a modal DM and `dm.normalisation = reference_std`, `dm.piston_weight` > 0; with "
         "`observation.dtype = float16`, `observation.max` <= 65504.\n";
  out << ao_config_registry().reference_tables(AoConfig{});
  return out.str();
}

}  // namespace sapps
