#pragma once
// The Strehl ratio of a pupil field at the science wavelength, as the WSL-AO env's Strehl reward reads
// it: the on-axis focal intensity over the unaberrated one, |Σ_p E_p|² / |Σ_p A_p|² (the lens's
// constant factors cancel), from a one-sample PupilReadout with no fibre modes that scales the phase
// maps it is given (radians at the sensing wavelength λ) by λ/λ_sci.
// optics/strehl.hpp holds the reference environment's focal-plane definitions.
#include "optics/pupil_readout.hpp"

namespace sapps {

template <typename Real>
class StrehlMeter {
 public:
  // spec: the env's readout spec (pupil, aperture, amplitude, focal length, sensing wavelength); its
  // wavelength, focal functions and samples are replaced here.
  StrehlMeter(ReadoutSpec spec, double science_wavelength);
  // screen, extra: phase maps in radians at the sensing wavelength; poly: turns at λ_sci (each may be null).
  double ratio(const Real* screen, const Real* extra, const double* poly) const;

 private:
  static ReadoutSpec on_axis(ReadoutSpec spec, double science_wavelength);
  PupilReadout<Real> readout_;
  double unaberrated_ = 0;  // |E(0)| of the unaberrated pupil
};

}  // namespace sapps
