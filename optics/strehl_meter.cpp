#include "optics/strehl_meter.hpp"

namespace sapps {

template <typename Real>
ReadoutSpec StrehlMeter<Real>::on_axis(ReadoutSpec spec, double science_wavelength) {
  spec.screen_scale = spec.wavelength / science_wavelength;
  spec.wavelength = science_wavelength;
  spec.focal_functions.clear();
  spec.sample_x = spec.sample_y = {0.0};
  return spec;
}

template <typename Real>
StrehlMeter<Real>::StrehlMeter(ReadoutSpec spec, double science_wavelength)
    : readout_(on_axis(spec, science_wavelength)) {
  int aperture_pixels = 0;
  for (double v : spec.aperture) aperture_pixels += v != 0;
  unaberrated_ = spec.amplitude * aperture_pixels * spec.pupil.pixel_area() / (science_wavelength * spec.focal_length);
}

template <typename Real>
double StrehlMeter<Real>::ratio(const Real* screen, const Real* extra, const double* poly) const {
  ReadoutResult r;
  readout_.evaluate(screen, extra, poly, r);
  return std::norm(r.samples[0]) / (unaberrated_ * unaberrated_);
}

template class StrehlMeter<float>;
template class StrehlMeter<double>;

}  // namespace sapps
