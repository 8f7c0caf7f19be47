#pragma once
// The few-pixel photodetector behind the focal plane, the WSL-AO env's only sensor: P × P pixels,
// each point-sampled at S × S sub-positions (S = 1: the reference's samples at the pixel centres),
// a pixel's value the sum of its samples' power times the sample area; then, optionally, shot noise
// (Poisson on the expected photo-electrons) and Gaussian read noise, in units of the signal.
#include <complex>
#include <vector>

#include "core/rng.hpp"

namespace sapps {

class Photodetector {
 public:
  Photodetector() = default;
  Photodetector(int pixels, int subsamples, double sample_area) : p_(pixels), s_(subsamples), area_(sample_area) {}
  // samples: (P·S)² complex fields, row-major; pixels: P² values.
  void bin(const std::complex<double>* samples, std::vector<double>& pixels) const;

 private:
  int p_ = 0, s_ = 1;
  double area_ = 0;
};

struct DetectorNoise {
  double photons = 0;      // photo-electrons per unit of signal
  bool shot = false;       // Poisson noise on photons · value
  double read_noise = 0;   // electrons rms
  bool active() const { return shot || read_noise > 0; }
  // value ← (Poisson(photons · value) + read_noise · N(0, 1)) / photons, per pixel, drawing from rng;
  // nothing (and no draw) when inactive.
  void apply(std::vector<double>& pixels, Rng& rng) const;
};

}  // namespace sapps
