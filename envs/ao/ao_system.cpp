#include "envs/ao/ao_system.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "core/npy.hpp"
#include "optics/aperture.hpp"
#include "optics/disk_harmonics.hpp"
#include "optics/infinite_screen.hpp"
#include "optics/shack_hartmann.hpp"
#include "optics/static_screen.hpp"
#include "optics/tikhonov.hpp"
#include "optics/tilt_measure.hpp"
#include "optics/zernike.hpp"
#include "optics/zonal_dm.hpp"

namespace {
constexpr double kDeg = 3.14159265358979323846 / 180;  // radians per degree (the config's angles are degrees)
}  // namespace

namespace sapps {

AoSystem::~AoSystem() = default;

AoSystem::AoSystem(const AoConfig& config) : config_(config) {
  const auto& sim = config_.sim;
  const double D = sim.telescope_diameter;
  pupil_ = Grid::symmetric(sim.pupil_pixels, D);
  aperture_ = circular_aperture(pupil_, D);
  for (double v : aperture_) aperture_pixels_ += v != 0;
  amplitude_ = 1.0 / std::sqrt(aperture_pixels_ * pupil_.pixel_area());  // total power 1

  // Deformable mirror.
  const auto& dm = config_.dm;
  surface_std_normalised_ = dm.normalisation == "reference_std";  // parsed once: read every step
  if (dm.type == "modal") {
    ModalDmBasis basis;
    const ModeNormalisation norm =
        surface_std_normalised_ ? ModeNormalisation::peak_to_peak_full_grid : ModeNormalisation::rms_in_aperture;
    if (dm.basis == "zernike") {
      basis = zernike_dm_basis(pupil_, aperture_, D, dm.num_modes, 1, norm);
    } else {
      // Disk harmonics (HCIPy's Neumann set, no piston): mode 0 is still the fixed piston slot, a
      // uniform map over the aperture, so that the action mapping is the same for both bases.
      const auto dh = disk_harmonic_basis(pupil_, dm.num_modes - 1, D, DiskBoundary::neumann);
      basis.modes.push_back(aperture_);
      basis.names.push_back("piston");
      for (size_t k = 0; k < dh.size(); ++k) {
        basis.modes.push_back(dh[k]);
        basis.names.push_back("DH" + std::to_string(k + 1));
      }
      for (auto& m : basis.modes) {
        double scale = 1;
        if (norm == ModeNormalisation::peak_to_peak_full_grid) {
          const auto [lo, hi] = std::minmax_element(m.begin(), m.end());
          scale = 1.0 / (*hi - *lo);
        } else {
          double ss = 0;
          for (size_t i = 0; i < m.size(); ++i) ss += aperture_[i] != 0 ? m[i] * m[i] : 0.0;
          scale = 1.0 / std::sqrt(ss / aperture_pixels_);
        }
        for (double& v : m) v *= scale;
      }
    }
    modal_dm_ = std::make_unique<ModalDm>(std::move(basis));
    action_dim_ = dm.num_modes - 1;  // mode 0 is the fixed piston
    // Reference weights: radial order + (c_rand − 1) for Zernike modes; disk harmonics weight 1 + (c_rand − 1).
    for (int j = 2; j <= dm.num_modes; ++j)
      action_weights_.push_back((dm.basis == "zernike" ? noll_to_nm(j).first : 1) - 1 + dm.c_rand);
  } else {
    ZonalDmParams zp;
    zp.actuators_across = dm.actuators_across;
    zp.coupling = dm.actuator_coupling;
    zp.stroke = dm.actuator_stroke;
    zonal_dm_ = std::make_unique<ZonalDmModel>(pupil_, D, zp);
    action_dim_ = zonal_dm_->num_actuators();
  }

  // Fibre.
  const auto& fb = config_.fiber;
  const double f = fb.focal_length > 0 ? fb.focal_length : D / (2 * fb.numerical_aperture);
  focal_ = Grid::symmetric(fb.focal_pixels, fb.focal_extent);
  if (fb.type == "step_index") {
    modes_ = step_index_fiber_modes(focal_, fb.core_radius, fb.numerical_aperture, sim.wavelength);
  } else {
    const double w = fb.mode_field_radius > 0 ? fb.mode_field_radius : matched_mode_field_radius(D, f, sim.wavelength);
    modes_.push_back(gaussian_fiber_mode(focal_, w));
  }
  fiber_ = FiberCoupling(modes_, focal_.pixel_area(), fb.length);

  // Detector: P pixels per axis, each point-sampled at S x S sub-positions (S = 1: the reference's
  // point samples at pixel centres times the pixel area).
  const auto& det = config_.detector;
  const int subsamples = det.type == "point" ? 1 : det.subsamples;
  const Grid samples = Grid::symmetric(det.pixels * subsamples, det.extent);
  detector_ = Photodetector(det.pixels, subsamples, samples.pixel_area());

  ReadoutSpec spec;
  spec.pupil = pupil_;
  spec.aperture = aperture_;
  spec.amplitude = amplitude_;
  spec.wavelength = sim.wavelength;
  spec.focal_length = f;
  spec.focal = focal_;
  spec.focal_functions.reserve(modes_.size());
  for (const auto& m : modes_) spec.focal_functions.push_back(m.field);
  spec.sample_x = spec.sample_y = samples.coords();
  spec.polynomial_degree = modal_dm_ && modal_dm_->has_polynomial() ? modal_dm_->basis().polynomial_degree : 0;
  spec.polynomial_radius = 0.5 * D;
  const bool want_strehl = config_.reward.strehl_weight != 0;
  if (float32()) readout_f_ = std::make_unique<PupilReadout<float>>(spec);
  else readout_d_ = std::make_unique<PupilReadout<double>>(spec);
  if (want_strehl) {
    if (float32()) strehl_f_ = std::make_unique<StrehlMeter<float>>(spec, sim.science_wavelength);
    else strehl_d_ = std::make_unique<StrehlMeter<double>>(spec, sim.science_wavelength);
  }

  // Unaberrated references: flat mirror, no atmosphere.
  AoMeasurement flat;
  if (float32()) measure<float>(nullptr, nullptr, flat);
  else measure<double>(nullptr, nullptr, flat);
  unaberrated_coupling_ = flat.coupling;
  unaberrated_obs_ = flat.obs;
  coupling_normaliser_ = config_.reward.coupling_normaliser > 0 ? config_.reward.coupling_normaliser : unaberrated_coupling_;
  observation_max_ = config_.observation.max > 0 ? config_.observation.max
                                                 : *std::max_element(unaberrated_obs_.begin(), unaberrated_obs_.end());

  const std::string& file = config_.atmosphere.screen_file;
  if (config_.atmosphere.enabled && !file.empty()) {
    const NpyArray a = load_npy(file);
    const int n = pupil_.n;
    if (a.shape != std::vector<int64_t>{n, n})
      throw FileError(file + ": screen shape must be (" + std::to_string(n) + ", " + std::to_string(n) +
                      ") to match sim.pupil_pixels");
    for (size_t i = 0; i < a.data.size(); ++i)
      if (!std::isfinite(a.data[i]))
        throw FileError(file + ": element " + std::to_string(i) + " is not finite");
    screen_file_ = a.data;
  }
  if (config_.atmosphere.enabled)
    static_screens_ = std::make_unique<StaticScreenGenerator>(pupil_, config_.atmosphere.outer_scale,
                                                              config_.atmosphere.static_oversampling);

  const auto& a = config_.atmosphere;
  if (a.enabled && layered_atmosphere(a)) {
    const HufnagelValley hv{a.hv_ground, a.hv_wind_rms};
    const BuftonWind wind{a.bufton_ground, a.bufton_peak, a.bufton_peak_altitude, a.bufton_peak_width};
    layers_ = profile_layers(a.layers, hv, wind);
    if (a.wind_profile == "constant")
      for (TurbulenceLayer& l : layers_) l.speed = a.velocity;
    for (TurbulenceLayer& l : layers_) l.direction = (a.wind_direction + a.wind_shear * l.altitude / 1000) * kDeg;
  }
  if (a.enabled && a.mode == "pass") {
    LeoPassParams p;
    p.altitude = config_.pass.altitude;
    p.max_elevation = config_.pass.max_elevation * kDeg;
    p.min_elevation = config_.pass.min_elevation * kDeg;
    pass_ = std::make_unique<LeoPass>(p);
  }
}

AoSystem::PassWindow AoSystem::pass_window(int w) const {
  PassWindow out;
  if (!pass_) return out;
  const double T = pass_->half_duration();
  const int K = config_.pass.windows;
  out.time = -T + (w % K + 0.5) * 2 * T / K;
  out.elevation = pass_->elevation(out.time);
  out.zenith_angle = pass_->zenith_angle(out.time);
  const double slew = pass_->slew_rate(out.time), s = std::sin(out.elevation);
  // The line of sight crosses a layer at altitude h at range h / sin ε and sweeps it at ω h / sin ε
  // along pass.track_direction; the layer's apparent wind is its own wind plus that sweep, as vectors.
  const double track = config_.pass.track_direction * kDeg;
  for (const TurbulenceLayer& l : layers_) {
    const double sweep = slew * l.altitude / s;
    if (l.direction == track) {  // along each other: the speeds add (exactly, with no round trip through x and y)
      out.layer_speeds.push_back(l.speed + sweep);
      out.layer_directions.push_back(l.direction);
      continue;
    }
    const double vx = l.speed * std::cos(l.direction) + sweep * std::cos(track);
    const double vy = l.speed * std::sin(l.direction) + sweep * std::sin(track);
    out.layer_speeds.push_back(std::hypot(vx, vy));
    out.layer_directions.push_back(std::atan2(vy, vx));
  }
  return out;
}

int AoSystem::num_actuators() const { return modal_dm_ ? modal_dm_->num_modes() : zonal_dm_->num_actuators(); }

const InfiniteScreenModel& AoSystem::infinite_screens() const {
  std::call_once(infinite_once_, [this] {
    infinite_screens_ = std::make_unique<InfiniteScreenModel>(pupil_, config_.atmosphere.outer_scale, 0,
                                                              config_.atmosphere.stencil_extra_pixel_p);
  });
  return *infinite_screens_;
}

const ShackHartmannSensor& AoSystem::shack_hartmann() const {
  std::call_once(sh_once_, [this] {
    if (!modal_dm_) throw ConfigError("dm.type", "the Shack-Hartmann baseline needs a modal mirror");
    const auto& c = config_.shack_hartmann;
    ShackHartmannParams p;
    p.lenslets = c.lenslets;
    p.f_number = c.f_number;
    p.wavelength = config_.sim.wavelength;
    p.star_magnitude = c.star_magnitude;
    p.frame_time = config_.atmosphere.time_step;
    p.photon_noise = c.photon_noise;
    p.optics = c.optics == "per_lenslet" ? ShackHartmannOptics::per_lenslet : ShackHartmannOptics::fresnel_fft;
    sh_ = std::make_unique<ShackHartmannSensor>(pupil_, aperture_, p);
    const auto conv = c.calibration == "reference" ? CalibrationConvention::reference : CalibrationConvention::corrected;
    const Eigen::MatrixXd im = interaction_matrix(*sh_, modal_dm_->basis().modes, 0.01 * config_.sim.wavelength, conv);
    const Eigen::MatrixXd r = tikhonov_inverse(im, c.rcond);
    sh_reconstructor_.resize(size_t(r.rows()) * r.cols());
    for (int i = 0; i < r.rows(); ++i)
      for (int j = 0; j < r.cols(); ++j) sh_reconstructor_[size_t(i) * r.cols() + j] = r(i, j);
  });
  return *sh_;
}

const std::vector<double>& AoSystem::shack_hartmann_reconstructor() const {
  shack_hartmann();
  return sh_reconstructor_;
}

void AoSystem::actuators_from_action(const double* action, double* act) const {
  const auto& dm = config_.dm;
  if (zonal_dm_) {
    for (int i = 0; i < action_dim_; ++i) act[i] = action[i] * dm.actuator_stroke;
    return;
  }
  if (surface_std_normalised_) {
    act[0] = dm.piston_weight;
    for (int i = 0; i < action_dim_; ++i) act[i + 1] = action[i] / action_weights_[i];
    const double s = modal_dm_->surface_std_full_grid(act);
    const double scale = s > 0 ? dm.c_mult * config_.sim.science_wavelength / s : 0.0;  // all-zero: flat
    for (int i = 0; i <= action_dim_; ++i) act[i] *= scale;
  } else {
    act[0] = 0;
    for (int i = 0; i < action_dim_; ++i) act[i + 1] = action[i] * dm.stroke;
  }
}

void AoSystem::action_from_actuators(const double* actuators, double* action) const {
  const auto& dm = config_.dm;
  const double bound = config_.action.bound;
  if (zonal_dm_) {
    for (int i = 0; i < action_dim_; ++i) action[i] = std::clamp(actuators[i] / dm.actuator_stroke, -bound, bound);
    return;
  }
  if (!surface_std_normalised_) {
    for (int i = 0; i < action_dim_; ++i) action[i] = std::clamp(actuators[i + 1] / dm.stroke, -bound, bound);
    return;
  }
  // The forward map is act = s·[p, a/w] with s > 0 setting the surface std to T = c_mult·λ_sci. For
  // the shape r = actuators[1:] the piston is free: find s with std([s·p, r]) = T. The squared std is
  // a quadratic in s, A s² + B s + C (read off at s = 0, ±1); then a = w·r/s.
  std::vector<double> c(actuators, actuators + action_dim_ + 1);
  const auto squared_std = [&](double s) {
    c[0] = s * dm.piston_weight;
    const double v = modal_dm_->surface_std_full_grid(c.data());
    return v * v;
  };
  const double f0 = squared_std(0), fp = squared_std(1), fm = squared_std(-1);
  const double A = 0.5 * (fp + fm) - f0, B = 0.5 * (fp - fm), C = f0;
  const double T = dm.c_mult * config_.sim.science_wavelength;
  const double disc = B * B - 4 * A * (C - T * T);
  double s = disc >= 0 && A > 0 ? (-B + std::sqrt(disc)) / (2 * A) : 0;
  // No positive solution: the shape alone is beyond the surface std (the closest is s at the vertex,
  // or as small as the action box allows).
  if (!(s > 0)) s = std::max(A > 0 ? -B / (2 * A) : 0.0, 1e-300);
  for (int i = 0; i < action_dim_; ++i) action[i] = std::clamp(action_weights_[i] * actuators[i + 1] / s, -bound, bound);
}

double AoSystem::surface_std(const double* actuators) const {
  return modal_dm_ ? modal_dm_->surface_std_full_grid(actuators) : 0.0;
}

void AoSystem::mirror_phase(const double* act, double wavelength, std::vector<double>& poly,
                            std::vector<double>& extra) const {
  // Reflection doubles the path: phase in turns = 2·surface/λ.
  if (modal_dm_ && modal_dm_->has_polynomial()) {
    const int np = modal_dm_->basis().polynomial_degree + 1;
    poly.resize(size_t(np) * np);
    modal_dm_->surface_polynomial(act, 2.0 / wavelength, poly.data());
    return;
  }
  extra.resize(pupil_.size());
  if (modal_dm_) modal_dm_->surface(act, extra.data());
  else zonal_dm_->surface(act, extra.data());
  const double k = 2 * 2 * M_PI / wavelength;  // radians per metre of surface
  for (double& v : extra) v *= k;
}

template <typename Real>
const PupilReadout<Real>& AoSystem::readout() const {
  if constexpr (sizeof(Real) == 4) return *readout_f_;
  else return *readout_d_;
}

template <typename Real>
const StrehlMeter<Real>& AoSystem::strehl_meter() const {
  if constexpr (sizeof(Real) == 4) return *strehl_f_;
  else return *strehl_d_;
}

template <typename Real>
void AoSystem::measure(const Real* screen, const double* actuators, AoMeasurement& out) const {
  thread_local std::vector<double> poly, extra_d;
  thread_local std::vector<Real> extra;
  thread_local ReadoutResult result;
  const bool has_mirror = actuators != nullptr;
  const double* poly_ptr = nullptr;
  const Real* extra_ptr = nullptr;
  if (has_mirror) {
    poly.clear();
    extra_d.clear();
    mirror_phase(actuators, config_.sim.wavelength, poly, extra_d);
    if (!poly.empty()) poly_ptr = poly.data();
    if (!extra_d.empty()) {
      extra.assign(extra_d.begin(), extra_d.end());
      extra_ptr = extra.data();
    }
  }
  readout<Real>().evaluate(screen, extra_ptr, poly_ptr, result);

  // The fused readout gave the field's overlaps with the fibre modes and the detector's samples.
  out.coupling = fiber_.power(result.overlaps.data());
  detector_.bin(result.samples.data(), out.obs);
  out.tilt_error = edge_band_tilt(out.obs, config_.detector.pixels, config_.reward.tilt_edge_width);

  out.strehl = -1;
  if ((sizeof(Real) == 4 ? bool(strehl_f_) : bool(strehl_d_))) {
    const double lsci = config_.sim.science_wavelength;
    const double* sp = nullptr;
    const Real* se = nullptr;
    if (has_mirror) {
      poly.clear();
      extra_d.clear();
      mirror_phase(actuators, lsci, poly, extra_d);
      if (!poly.empty()) sp = poly.data();
      if (!extra_d.empty()) {
        // the mirror's maps are radians at λ_sci already: to the meter's sensing-wavelength radians
        const double undo = config_.sim.science_wavelength / config_.sim.wavelength;
        extra.resize(extra_d.size());
        for (size_t i = 0; i < extra_d.size(); ++i) extra[i] = Real(extra_d[i] * undo);
        se = extra.data();
      }
    }
    out.strehl = strehl_meter<Real>().ratio(screen, se, sp);
  }
}

template void AoSystem::measure<float>(const float*, const double*, AoMeasurement&) const;
template void AoSystem::measure<double>(const double*, const double*, AoMeasurement&) const;

}  // namespace sapps
