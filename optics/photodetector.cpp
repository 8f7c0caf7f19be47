#include "optics/photodetector.hpp"

namespace sapps {

void Photodetector::bin(const std::complex<double>* samples, std::vector<double>& pixels) const {
  const int ns = p_ * s_;
  pixels.assign(size_t(p_) * p_, 0.0);
  for (int ty = 0; ty < ns; ++ty)
    for (int tx = 0; tx < ns; ++tx) pixels[(ty / s_) * p_ + tx / s_] += std::norm(samples[ty * ns + tx]) * area_;
}

void DetectorNoise::apply(std::vector<double>& pixels, Rng& rng) const {
  if (!active()) return;
  for (double& v : pixels) {
    double e = photons * v;
    if (shot) e = rng.poisson(e);
    if (read_noise > 0) e += read_noise * rng.normal();
    v = e / photons;
  }
}

}  // namespace sapps
