#include "control/shack_hartmann_controller.hpp"

#include <cmath>

#include "optics/shack_hartmann.hpp"

namespace sapps {

ShackHartmannController::ShackHartmannController(const AoSystem& system, uint64_t seed)
    : system_(system), noise_(seed, 0x5348) {
  const ShackHartmannSensor& sh = system_.shack_hartmann();
  num_modes_ = system_.num_actuators();
  num_slopes_ = sh.num_slopes();
  packed_ = sh.packed_size();
  float64_ = sh.params().optics == ShackHartmannOptics::fresnel_fft;
  // Mirror phase per mode on the sensor's pixels: reflection doubles the surface.
  const double k = 2 * 2 * M_PI / system_.config().sim.wavelength;
  if (float64_) {
    d_.modes.assign(size_t(num_modes_) * packed_, 0.0);
  } else {
    f_.modes.assign(size_t(num_modes_) * packed_, 0.0f);
  }
  std::vector<double> full(system_.pupil().size()), packed(packed_);
  for (int j = 0; j < num_modes_; ++j) {
    const auto& m = system_.modal_dm()->basis().modes[j];
    for (size_t p = 0; p < full.size(); ++p) full[p] = k * m[p];
    sh.pack(full.data(), packed.data());
    for (int i = 0; i < packed_; ++i) {
      if (float64_) {
        d_.modes[size_t(j) * packed_ + i] = packed[i];
      } else {
        f_.modes[size_t(j) * packed_ + i] = float(packed[i]);
      }
    }
  }
  commands_.assign(num_modes_, 0.0);
  slopes_.resize(num_slopes_);
  (float64_ ? d_.screen.resize(packed_) : f_.screen.resize(packed_));
  (float64_ ? d_.phase.resize(packed_) : f_.phase.resize(packed_));
}

void ShackHartmannController::restart() { std::fill(commands_.begin(), commands_.end(), 0.0); }

template <class Real>
void ShackHartmannController::iterate_with(Phases<Real>& p, int iterations) {
  const ShackHartmannSensor& sh = system_.shack_hartmann();
  const auto& c = system_.config().shack_hartmann;
  const auto& recon = system_.shack_hartmann_reconstructor();
  {
    std::vector<double> packed(packed_);
    sh.pack(screen_.data(), packed.data());
    for (int i = 0; i < packed_; ++i) p.screen[i] = Real(packed[i]);
  }
  const double photons = sh.photon_flux() * system_.config().atmosphere.time_step;
  Rng* noise = c.photon_noise ? &noise_ : nullptr;
  for (int it = 0; it < iterations; ++it) {
    Real* __restrict ph = p.phase.data();
    const Real* __restrict sc = p.screen.data();
    for (int i = 0; i < packed_; ++i) ph[i] = sc[i];
    for (int j = 0; j < num_modes_; ++j) {
      const Real a = Real(commands_[j]);
      if (a == 0) continue;
      const Real* __restrict m = p.modes.data() + size_t(j) * packed_;
#pragma omp simd
      for (int i = 0; i < packed_; ++i) ph[i] += a * m[i];
    }
    sh.measure_packed(p.phase.data(), noise, slopes_.data(), photons);
    for (int j = 0; j < num_modes_; ++j) {
      double r = 0;
      const double* row = recon.data() + size_t(j) * num_slopes_;
      for (int s = 0; s < num_slopes_; ++s) r += row[s] * slopes_[s];
      commands_[j] = (1 - c.leakage) * commands_[j] - c.gain * r;
    }
  }
}

void ShackHartmannController::iterate(const AoEnv& env, int iterations) {
  env.screen_phase(screen_);
  if (float64_) {
    iterate_with(d_, iterations);
  } else {
    iterate_with(f_, iterations);
  }
}

const std::vector<double>& ShackHartmannController::next_commands(const AoEnv& env) {
  iterate(env, system_.config().shack_hartmann.iterations);
  return commands_;
}

void ShackHartmannController::step(AoEnv& env, Transition& out) {
  iterate(env, system_.config().shack_hartmann.iterations);  // on the previous step's atmosphere
  env.step_actuators(commands_, out);
}

void ShackHartmannController::converge(AoEnv& env, int iterations, Transition& out) {
  iterate(env, iterations);
  env.measure_now(&commands_, out);
}

}  // namespace sapps
