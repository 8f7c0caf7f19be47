#pragma once
// The immutable optical system of a WSL-AO env (MuJoCo's mjModel): grids, mirror modes, fibre modes,
// precomputed pupil-plane readouts and screen models. Built once from a config and shared, read-only,
// by every env of a vector env; each env keeps only its small mutable state (ao_env.hpp).
#include <complex>
#include <memory>
#include <mutex>
#include <vector>

#include "envs/ao/ao_config.hpp"
#include "optics/fiber_coupling.hpp"
#include "optics/fiber_modes.hpp"
#include "optics/grid.hpp"
#include "optics/leo_pass.hpp"
#include "optics/modal_dm.hpp"
#include "optics/turbulence_profile.hpp"
#include "optics/photodetector.hpp"
#include "optics/pupil_readout.hpp"
#include "optics/strehl_meter.hpp"

namespace sapps {

class StaticScreenGenerator;
class InfiniteScreenModel;
class ZonalDmModel;
class ShackHartmannSensor;

struct AoMeasurement {
  std::vector<double> obs;  // detector pixels, float64, before quantisation and noise
  double coupling = 0;
  double tilt_error = 0;
  double strehl = -1;       // < 0: not computed
};

class AoSystem {
 public:
  explicit AoSystem(const AoConfig& config);
  ~AoSystem();

  const AoConfig& config() const { return config_; }
  bool float32() const { return config_.sim.precision == "float32"; }
  const Grid& pupil() const { return pupil_; }
  const std::vector<double>& aperture() const { return aperture_; }
  int aperture_pixels() const { return aperture_pixels_; }
  const ModalDm* modal_dm() const { return modal_dm_.get(); }
  const ZonalDmModel* zonal_dm() const { return zonal_dm_.get(); }
  int num_actuators() const;
  int action_dim() const { return action_dim_; }
  const std::vector<FiberMode>& fiber_modes() const { return modes_; }
  int detector_pixels() const { return config_.detector.pixels; }
  double unaberrated_coupling() const { return unaberrated_coupling_; }
  const std::vector<double>& unaberrated_obs() const { return unaberrated_obs_; }
  double coupling_normaliser() const { return coupling_normaliser_; }
  double observation_max() const { return observation_max_; }
  const StaticScreenGenerator& static_screens() const { return *static_screens_; }
  // The screen of atmosphere.screen_file (validated at construction), or null.
  const std::vector<double>* screen_file_phase() const { return screen_file_.empty() ? nullptr : &screen_file_; }
  // The frozen-flow layers beyond the reference's one (atmosphere.layers > 1, a wind profile, or a
  // pass): altitude, share of Cn² and wind speed of each; empty for the reference's single layer.
  const std::vector<TurbulenceLayer>& turbulence_layers() const { return layers_; }
  // atmosphere.mode = pass: the pass; null otherwise.
  const LeoPass* leo_pass() const { return pass_.get(); }
  // The pass at window w (0 … pass.windows − 1): its zenith angle (rad) and each layer's speed
  // (its wind plus the line of sight's slew across it, m/s).
  struct PassWindow {
    double time = 0, elevation = 0, zenith_angle = 0;
    std::vector<double> layer_speeds;
    std::vector<double> layer_directions;  // rad, each layer's apparent wind turned from the reference's flow
  };
  PassWindow pass_window(int w) const;
  // The extrusion model of frozen-flow screens; built on first use (thread-safe).
  const InfiniteScreenModel& infinite_screens() const;
  // The Shack-Hartmann sensor and its reconstructor (modes x slopes); built on first use (thread-safe).
  const ShackHartmannSensor& shack_hartmann() const;
  const std::vector<double>& shack_hartmann_reconstructor() const;  // row-major num_actuators x num_slopes

  // Mirror actuators (metres per mode, or per actuator) from a validated action.
  void actuators_from_action(const double* action, double* actuators) const;
  // Its inverse: the action whose mirror is `actuators` up to piston (which no measure sees), as a
  // teacher that sets the mirror in metres is heard through the action space. Exact when that mirror
  // fits the mapping (reference_std: its shape at the fixed surface std; stroke: within the stroke);
  // otherwise the nearest such action, clipped to the action box.
  void action_from_actuators(const double* actuators, double* action) const;
  // Surface std over the full grid (the reference's normalisation quantity), modal DMs only.
  double surface_std(const double* actuators) const;
  // One measurement of the pupil field with the given screen (radians at sim.wavelength, may be null)
  // and mirror (actuators in metres; null = flat mirror).
  template <typename Real>
  void measure(const Real* screen, const double* actuators, AoMeasurement& out) const;

 private:
  template <typename Real>
  const PupilReadout<Real>& readout() const;
  template <typename Real>
  const StrehlMeter<Real>& strehl_meter() const;
  void mirror_phase(const double* actuators, double wavelength, std::vector<double>& poly, std::vector<double>& extra) const;

  AoConfig config_;
  Grid pupil_, focal_;
  std::vector<double> aperture_;
  int aperture_pixels_ = 0;
  double amplitude_ = 0;
  std::unique_ptr<ModalDm> modal_dm_;
  std::unique_ptr<ZonalDmModel> zonal_dm_;
  std::vector<double> action_weights_;
  bool surface_std_normalised_ = false;  // dm.normalisation = reference_std
  int action_dim_ = 0;
  std::vector<FiberMode> modes_;
  FiberCoupling fiber_;
  Photodetector detector_;
  std::unique_ptr<PupilReadout<float>> readout_f_;
  std::unique_ptr<PupilReadout<double>> readout_d_;
  std::unique_ptr<StrehlMeter<float>> strehl_f_;
  std::unique_ptr<StrehlMeter<double>> strehl_d_;
  double unaberrated_coupling_ = 0, coupling_normaliser_ = 0, observation_max_ = 0;
  std::vector<double> unaberrated_obs_;
  std::unique_ptr<StaticScreenGenerator> static_screens_;
  std::vector<double> screen_file_;
  std::vector<TurbulenceLayer> layers_;
  std::unique_ptr<LeoPass> pass_;
  mutable std::once_flag infinite_once_, sh_once_;
  mutable std::unique_ptr<InfiniteScreenModel> infinite_screens_;
  mutable std::unique_ptr<ShackHartmannSensor> sh_;
  mutable std::vector<double> sh_reconstructor_;
};

}  // namespace sapps
