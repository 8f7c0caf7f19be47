#pragma once
// Every setting of the WSL-AO environment, with its default, in one typed struct. The defaults are the
// thesis's reference environment (configs/thesis.toml restates them); configs/physical.toml fixes its
// oddities. Keys in TOML are "section.name"; docs/config.md lists each with its allowed range.
#include <string>

namespace sapps {

struct AoConfig {
  struct Sim {
    std::string precision = "float64";  // float64 | float32
    long long seed = 0;                 // base seed: env i of a vector env uses stream i
    int pupil_pixels = 240;             // even
    double telescope_diameter = 0.5;    // m
    double wavelength = 1.5e-6;         // m, everything simulated runs at this wavelength
    double science_wavelength = 2.2e-6; // m, DM scale (c_mult·λ_sci) and Strehl
  } sim;

  struct Atmosphere {
    bool enabled = true;
    std::string mode = "dynamic";       // quasi_static | semi_dynamic | dynamic | pass (dynamic over a LEO pass)
    double r0 = 0.10;                   // m, Fried parameter at r0_wavelength
    double r0_wavelength = 2.2e-6;      // m
    double outer_scale = 10.0;          // m
    double velocity = 50.0;             // m/s along +x (dynamic mode)
    double time_step = 1e-4;            // s per env step
    std::string screen_file;            // .npy, radians at sim.wavelength; replaces the random initial screen
    std::string shift_interpolation = "spline5";  // spline5 (reference) | cubic | linear
    int static_oversampling = 16;       // low-frequency grid refinement of the initial screen
    double stencil_extra_pixel_p = 0.5; // extrusion stencil: geometric(p) offset of the extra pixel per row (0.5: reference)
    std::string screens = "per_env";    // per_env: each env its own screen stream | shared: every env the same screen
    // Beyond the reference's one frozen layer (optics/turbulence_profile.hpp, optics/layered_atmosphere.hpp):
    int layers = 1;                     // frozen-flow layers: octave bins of the Hufnagel–Valley profile below
    std::string wind_profile = "constant";  // constant: every layer at velocity | bufton: each layer its Bufton speed
    double wind_direction = 0.0;        // deg: the ground layer's flow turned from the reference's (its phase moves to −x), +x → +y
    double wind_shear = 0.0;            // deg per km of altitude: a layer at h flows along wind_direction + shear·h
    double zenith_angle = 0.0;          // deg, of the line of sight: r0 = atmosphere.r0 · cos(ζ)^(3/5) (mode pass: the pass's)
    double hv_ground = 1.7e-14;         // Hufnagel–Valley A, m^(-2/3) (HV 5/7): the layers' shares of Cn²
    double hv_wind_rms = 21.0;          // Hufnagel–Valley w, m/s (HV 5/7)
    double bufton_ground = 5.0;         // m/s, Bufton wind at the ground
    double bufton_peak = 30.0;          // m/s, its jet above the ground wind
    double bufton_peak_altitude = 9400.0;  // m
    double bufton_peak_width = 4800.0;  // m
  } atmosphere;

  // atmosphere.mode = pass: a circular LEO orbit over the station (optics/leo_pass.hpp). An episode is
  // short beside a pass (episode.steps × time_step), so each flies at one window of the pass: the pass
  // from rise to set is cut into `windows` windows, and env i's e-th episode after a seeded reset is
  // window (i + e) mod windows. Its zenith angle sets r0, its slew rate adds the apparent wind
  // ω·h/sin ε to each layer at altitude h.
  struct Pass {
    double altitude = 500e3;            // m
    double max_elevation = 90.0;        // deg, at closest approach
    double min_elevation = 10.0;        // deg, the pass runs while the elevation is above this
    int windows = 25;
    double track_direction = 0.0;       // deg, as wind_direction: the way the line of sight's sweep moves the layers
  } pass;

  struct Dm {
    std::string type = "modal";         // modal | zonal
    std::string basis = "zernike";      // zernike | disk_harmonic (modal)
    int num_modes = 10;                 // including the fixed piston when piston_weight != 0
    std::string normalisation = "reference_std";  // reference_std | stroke
    double c_mult = 0.2;                // reference_std: surface std over the full grid = c_mult·λ_sci
    double piston_weight = 1.0;         // reference_std: fixed piston coefficient (c_mode1)
    double c_rand = 1.0;                // action weights are radial order + (c_rand - 1): w = [1,1,2,2,2,3,3,3,3]
    double stroke = 0.5e-6;             // stroke: |action|=1 moves a mode coefficient by this many metres
    int actuators_across = 12;          // zonal
    double actuator_coupling = 0.15;    // zonal
    double actuator_stroke = 5e-6;      // zonal, m
    double lag_time_constant = 0.0;     // s, first-order lag of the mirror, modal or zonal (0 = none)
  } dm;

  struct Action {
    double bound = 1.0;                 // env Box is [-bound, bound]^dim
    std::string out_of_range = "clip";  // clip | error
  } action;

  struct Fiber {
    std::string type = "step_index";    // step_index | single_mode
    double core_radius = 9e-6;          // m, step_index
    double numerical_aperture = 0.14;
    double length = 10.0;               // m, only enters the reference's mode phases
    double focal_length = 0.0;          // m, 0 = D / (2 NA)
    double mode_field_radius = 0.0;     // m, single_mode: 0 = matched to the unaberrated focal spot
    int focal_pixels = 128;
    double focal_extent = 52.5e-6;      // m
  } fiber;

  struct Detector {
    std::string type = "point";         // point (reference: intensity at pixel centres x pixel area) | pixel
    int pixels = 5;                     // per axis
    double extent = 52.5e-6;            // m
    int subsamples = 4;                 // pixel: point samples per pixel per axis
    bool shot_noise = false;            // pixel detector photon noise
    double photons = 1e6;               // expected photo-electrons for the whole unit-power beam per frame
    double read_noise = 0.0;            // electrons rms per pixel
  } detector;

  struct Observation {
    std::string dtype = "float16";      // float16 (reference rounding) | float32 | float64
    double max = 3.017;                 // Box upper bound (reference obs_max)
  } observation;

  struct Reward {
    double coupling_weight = 1.0;
    double coupling_normaliser = 0.757; // reference: stale 4.5 µm fibre value
    double tilt_weight = 0.05;          // subtracted
    int tilt_edge_width = 2;
    double ssim_weight = 0.0;
    double strehl_weight = 0.0;
    bool threshold_enabled = false;
    double threshold = 0.0;             // rewards below it become -1
  } reward;

  struct Episode {
    int steps = 20;
    bool flat_mirror_at_reset = false;
  } episode;

  struct ShackHartmann {
    int lenslets = 12;
    double f_number = 50;
    bool photon_noise = true;
    double star_magnitude = -5;
    double gain = 0.3;
    double leakage = 0.01;
    int iterations = 10;                // loop iterations per env step
    std::string calibration = "reference";  // reference (2x derivative) | corrected
    double rcond = 1e-3;
    std::string optics = "reference";   // reference (whole-plane Fresnel FFT, HCIPy's) | per_lenslet
  } shack_hartmann;

  struct Spgd {
    double gain = 2.0;
    double perturbation = 0.05;         // action units
    int iterations = 10;                // per env step
  } spgd;
};

// Whether the atmosphere is more than the reference's one frozen layer: several layers, a wind
// profile, a turned wind or a pass (optics/layered_atmosphere.hpp) — the one rule the checks and AoSystem share.
inline bool layered_atmosphere(const AoConfig::Atmosphere& a) {
  return a.layers > 1 || a.wind_profile == "bufton" || a.mode == "pass" || a.wind_direction != 0 || a.wind_shear != 0;
}

}  // namespace sapps
