#include "envs/ao/ao_env.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.hpp"
#include "core/float16.hpp"
#include "optics/infinite_screen.hpp"
#include "optics/layered_atmosphere.hpp"
#include "optics/ssim.hpp"
#include "optics/static_screen.hpp"
#include "optics/von_karman.hpp"
#include "optics/zonal_dm.hpp"

namespace sapps {

namespace {
constexpr double kDegree = 3.14159265358979323846 / 180;
}  // namespace

// Env i's screens come from stream 2i; with atmosphere.screens = shared every env takes stream 0
// (env 0's), so all envs of a seed see one turbulence profile. Noise streams stay per env (2i + 1).
uint64_t AoEnv::screen_stream() const {
  return system_->config().atmosphere.screens == "shared" ? 0 : 2 * uint64_t(index_);
}

AoEnv::AoEnv(std::shared_ptr<const AoSystem> system, int index, uint64_t seed)
    : system_(std::move(system)), index_(index), screen_rng_(seed, screen_stream()), noise_rng_(seed, 2 * uint64_t(index) + 1) {
  const auto& c = system_->config();
  const int p = c.detector.pixels;
  obs_space_ = Box::uniform({p * p}, 0.0, system_->observation_max(), c.observation.dtype);
  refuse_out_of_range_ = c.action.out_of_range == "error";
  if (c.detector.type == "pixel") noise_ = {c.detector.photons, c.detector.shot_noise, c.detector.read_noise};
  // Parsed once: quantise runs on every element of every observation.
  obs_dtype_ = c.observation.dtype == "float16"   ? ObsDtype::float16
               : c.observation.dtype == "float32" ? ObsDtype::float32
                                                  : ObsDtype::float64;
  action_space_ = Box::uniform({system_->action_dim()}, -c.action.bound, c.action.bound, "float64");
  const double stroke = system_->zonal_dm() ? system_->zonal_dm()->params().stroke : std::numeric_limits<double>::infinity();
  mirror_ = MirrorState(system_->num_actuators(), c.dm.lag_time_constant, stroke);
}

std::vector<double> AoEnv::clip_action(const std::vector<double>& action) const {
  check_action(action, size_t(action_space_.size()));
  const double b = system_->config().action.bound;
  std::vector<double> a = action;
  for (size_t i = 0; i < a.size(); ++i) {
    if (std::fabs(a[i]) <= b) continue;
    if (refuse_out_of_range_) {
      std::ostringstream msg;
      msg << "action[" << i << "] = " << a[i] << " is outside [-" << b << ", " << b << "]";
      throw InputError(msg.str());
    }
    a[i] = std::clamp(a[i], -b, b);
  }
  return a;
}

void AoEnv::quantise(const std::vector<double>& obs, std::vector<double>& out) const {
  out.resize(obs.size());
  switch (obs_dtype_) {
    case ObsDtype::float16:
      for (size_t i = 0; i < obs.size(); ++i) out[i] = round_to_float16(obs[i]);
      break;
    case ObsDtype::float32:
      for (size_t i = 0; i < obs.size(); ++i) out[i] = double(float(obs[i]));
      break;
    case ObsDtype::float64:
      std::copy(obs.begin(), obs.end(), out.begin());
      break;
  }
}

void AoEnv::finish_transition(Transition& out, bool count_step) {
  const auto& c = system_->config();
  std::vector<double> obs = last_.obs;
  noise_.apply(obs, noise_rng_);  // a pixel detector's shot and read noise, if any
  quantise(obs, out.obs);
  const auto& r = c.reward;
  double reward = r.coupling_weight * last_.coupling / system_->coupling_normaliser() - r.tilt_weight * last_.tilt_error;
  if (r.ssim_weight != 0) {
    const int p = c.detector.pixels;
    const double s = ssim_2d(last_.obs.data(), system_->unaberrated_obs().data(), p, p, system_->observation_max());
    out.info.set("ssim", s);
    reward += r.ssim_weight * s;
  }
  if (last_.strehl >= 0) {
    out.info.set("strehl", last_.strehl);
    reward += r.strehl_weight * last_.strehl;
  }
  if (r.threshold_enabled && reward < r.threshold) reward = -1.0;
  out.reward = reward;
  out.terminated = false;
  if (count_step) ++episode_step_;
  out.truncated = count_step && episode_step_ >= c.episode.steps;
  out.info.set("coupling", last_.coupling);
  out.info.set("tilt_error", last_.tilt_error);
  out.info.set("dm_surface_std", system_->surface_std(mirror_.positions().data()));
  out.info.set("time", time_);
  atmosphere_info(out.info);
}

namespace {

template <typename Real>
class AoEnvImpl final : public AoEnv {
 public:
  AoEnvImpl(std::shared_ptr<const AoSystem> system, int index, uint64_t seed) : AoEnv(std::move(system), index, seed) {
    const auto& a = system_->config().atmosphere;
    if (a.enabled) {
      r0_ = r0_at(a.r0, a.r0_wavelength, system_->config().sim.wavelength);
      // atmosphere.r0 is the zenith value: a slanted line of sight crosses more turbulence.
      if (a.zenith_angle != 0 && a.mode != "pass") r0_ *= std::pow(std::cos(a.zenith_angle * kDegree), 0.6);
      dynamic_ = a.mode == "dynamic" || a.mode == "pass";
      layered_ = !system_->turbulence_layers().empty();
      for (const TurbulenceLayer& l : system_->turbulence_layers()) {
        layer_speeds_.push_back(l.speed);
        layer_directions_.push_back(l.direction);
      }
      // The screen (about 1 MB of state) is allocated and drawn when first needed (reset or step):
      // building many envs stays cheap, and a seeded reset does not draw twice.
    }
  }

  void reset(std::optional<uint64_t> seed, std::vector<double>& obs, Info& info) override {
    const auto& c = system_->config();
    episodes_since_seed_ = seed ? 0 : episodes_since_seed_ + 1;
    if (system_->leo_pass()) enter_pass_window();
    if (seed) {
      screen_rng_ = Rng(*seed, screen_stream());
      noise_rng_ = Rng(*seed, 2 * uint64_t(index_) + 1);
      time_ = 0;
      if (c.atmosphere.enabled) draw_screen();
    } else if (c.atmosphere.enabled && (c.atmosphere.mode == "semi_dynamic" || !has_screen_)) {
      draw_screen();  // a new screen each episode (the reference repeats one: A§12 item 10)
    }
    // A seeded reset starts the env afresh (Gymnasium's contract: the same seed, the same episode),
    // so it flattens the mirror too; an unseeded one keeps the last shape unless the config says not.
    if (seed || c.episode.flat_mirror_at_reset) {
      mirror_.flatten();
    }
    episode_step_ = 0;
    Transition t;
    measure_now(&mirror_.positions(), t, false);
    obs = t.obs;
    info = t.info;
  }

  void step(const std::vector<double>& action, Transition& out) override {
    const std::vector<double> a = clip_action(action);
    std::vector<double> act(size_t(mirror_.size()));
    system_->actuators_from_action(a.data(), act.data());
    step_actuators(act, out);
  }

  void step_actuators(const std::vector<double>& actuators, Transition& out) override {
    if (int(actuators.size()) != mirror_.size())
      throw InputError("mirror command has " + std::to_string(actuators.size()) + " values, expected " +
                       std::to_string(mirror_.size()));
    set_mirror(actuators);
    advance_time();
    measure_mirror(false);
    finish_transition(out, true);
  }

  void step_flat(Transition& out) override {
    mirror_.flatten();
    advance_time();
    measure_mirror(true);
    finish_transition(out, true);
  }

  void advance_time() override {
    ensure_screen();
    const auto& a = system_->config().atmosphere;
    time_ += a.time_step;
    if (layered_ && layered_atm_) {
      for (size_t i = 0; i < layer_speeds_.size(); ++i) layer_distances_[i] = layer_speeds_[i] * a.time_step;
      layered_atm_->advance(layer_distances_, screen_rng_);
    } else if (screen_ && dynamic_) {
      screen_->advance(a.velocity * a.time_step, screen_rng_);
    }
  }

  void measure_now(const std::vector<double>* actuators, Transition& out, bool count_step) override {
    ensure_screen();
    if (actuators && actuators != &mirror_.positions()) set_mirror(*actuators);
    if (!actuators) mirror_.flatten();
    measure_mirror(actuators == nullptr);
    finish_transition(out, count_step);
  }

  void screen_phase(std::vector<double>& out) const override {
    ensure_screen();
    const int n = system_->pupil().size();
    out.assign(n, 0.0);
    const Real* p = phase();
    if (p) std::copy(p, p + n, out.begin());
  }

  void set_screen(const std::vector<double>& phase) override { load_screen(phase); }

  void load_screen(const std::vector<double>& phase) const {
    if (layered_) throw InputError("a fixed screen replaces the reference's one layer; this env has several (or a pass)");
    if (int(phase.size()) != system_->pupil().size())
      throw InputError("screen has " + std::to_string(phase.size()) + " values, expected " +
                       std::to_string(system_->pupil().size()));
    if (dynamic_) infinite().set_screen(phase.data());
    else static_.assign(phase.begin(), phase.end());
    has_screen_ = true;
  }

  void new_screen() override { draw_screen(); }

 private:
  void ensure_screen() const {
    if (!has_screen_ && system_->config().atmosphere.enabled) draw_screen();
  }

  const Real* phase() const {
    if (!has_screen_) return nullptr;
    if (layered_) return layered_atm_->phase();
    return dynamic_ ? screen_->phase() : static_.data();
  }

  // The layers of atmosphere.layers > 1, a wind profile or a pass, created on first use.
  LayeredAtmosphere<Real>& layered() const {
    if (!layered_atm_) {
      std::vector<double> fractions;
      for (const TurbulenceLayer& l : system_->turbulence_layers()) fractions.push_back(l.fraction);
      layered_atm_ = std::make_unique<LayeredAtmosphere<Real>>(system_->infinite_screens(), system_->static_screens(),
                                                               fractions, current_r0(), interpolation());
      layered_atm_->set_directions(layer_directions_);
      layer_distances_.assign(fractions.size(), 0.0);
    }
    return *layered_atm_;
  }

  // The pass window of this episode (env i's e-th episode after a seeded reset: window (i + e)):
  // its zenith angle sets r0, its slew the layers' speeds.
  void enter_pass_window() {
    window_ = system_->pass_window(index_ + episodes_since_seed_);
    layer_speeds_ = window_.layer_speeds;
    layer_directions_ = window_.layer_directions;
    if (layered_atm_) {
      layered_atm_->set_r0(current_r0());
      layered_atm_->set_directions(layer_directions_);
    }
  }

  double current_r0() const {
    return system_->leo_pass() ? r0_ * std::pow(std::cos(window_.zenith_angle), 0.6) : r0_;
  }

  ShiftInterpolation interpolation() const {
    const std::string& si = system_->config().atmosphere.shift_interpolation;
    return si == "spline5" ? ShiftInterpolation::spline5 : si == "cubic" ? ShiftInterpolation::cubic : ShiftInterpolation::linear;
  }

  void atmosphere_info(Info& info) const override {
    if (!layered_) return;
    info.set("r0", current_r0());
    if (system_->leo_pass()) {
      info.set("elevation", window_.elevation / kDegree);
      info.set("pass_time", window_.time);
    }
  }

  // The frozen-flow screen of dynamic mode, created on first use.
  InfiniteScreen<Real>& infinite() const {
    if (!screen_) {
      screen_ = std::make_unique<InfiniteScreen<Real>>(system_->infinite_screens(), system_->static_screens(), r0_,
                                                       interpolation());
    }
    return *screen_;
  }

  void draw_screen() const {
    const auto* file = system_->screen_file_phase();
    if (file) {
      load_screen(*file);
      return;
    }
    if (layered_) {
      layered().reset(screen_rng_);
    } else if (dynamic_) {
      infinite().reset(screen_rng_);
    } else {
      static_.resize(system_->pupil().size());
      system_->static_screens().generate(screen_rng_, r0_, static_.data());
    }
    has_screen_ = true;
  }

  // The command is held for one time step (through the mirror's stroke and lag).
  void set_mirror(const std::vector<double>& actuators) { mirror_.command(actuators.data(), system_->config().atmosphere.time_step); }

  void measure_mirror(bool flat) {
    system_->measure<Real>(phase(), flat ? nullptr : mirror_.positions().data(), last_);
  }

  double r0_ = 0;
  bool dynamic_ = false;
  // The screen is state drawn lazily from screen_rng_ (see the constructor).
  mutable bool has_screen_ = false;
  mutable std::unique_ptr<InfiniteScreen<Real>> screen_;
  mutable std::vector<Real> static_;
  bool layered_ = false;  // several layers, a wind profile or a pass (optics/layered_atmosphere.hpp)
  mutable std::unique_ptr<LayeredAtmosphere<Real>> layered_atm_;
  mutable std::vector<double> layer_distances_;
  std::vector<double> layer_speeds_;  // m/s per layer (the pass window's, in a pass)
  std::vector<double> layer_directions_;  // rad per layer, turned from the reference's flow (likewise)
  int episodes_since_seed_ = 0;
  AoSystem::PassWindow window_;
};

}  // namespace

std::unique_ptr<AoEnv> AoEnv::create(std::shared_ptr<const AoSystem> system, int index, uint64_t seed) {
  if (system->float32()) return std::make_unique<AoEnvImpl<float>>(std::move(system), index, seed);
  return std::make_unique<AoEnvImpl<double>>(std::move(system), index, seed);
}

}  // namespace sapps
