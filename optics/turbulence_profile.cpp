#include "optics/turbulence_profile.hpp"

#include <cmath>
#include <numbers>

#include "core/error.hpp"

namespace sapps {

double hufnagel_valley_cn2(double h, const HufnagelValley& p) {
  const double w = p.wind_rms / 27.0;
  return 0.00594 * w * w * std::pow(1e-5 * h, 10) * std::exp(-h / 1000.0) + 2.7e-16 * std::exp(-h / 1500.0) +
         p.ground * std::exp(-h / 100.0);
}

double hufnagel_valley_integral(const HufnagelValley& p) {
  // ∫ h^10 e^(−h/1000) dh = 10! · 1000^11.
  const double w = p.wind_rms / 27.0;
  return 0.00594 * w * w * 1e-50 * 3628800.0 * std::pow(1000.0, 11) + 2.7e-16 * 1500.0 + p.ground * 100.0;
}

double bufton_wind(double h, const BuftonWind& p) {
  const double x = (h - p.peak_altitude) / p.peak_width;
  return p.ground + p.peak * std::exp(-x * x);
}

namespace {

// Simpson's rule of f over [a, b] in n (even) intervals.
template <class F>
double simpson(F f, double a, double b, int n) {
  const double step = (b - a) / n;
  double s = f(a) + f(b);
  for (int i = 1; i < n; ++i) s += (i % 2 ? 4.0 : 2.0) * f(a + i * step);
  return s * step / 3.0;
}

// The integral over [a, b], in pieces of at most 2 m below 3 km and 20 m above (the ground term's
// scale is 100 m; the Bufton jet's, kilometres).
template <class F>
double integrate(F f, double a, double b) {
  double total = 0;
  const double split = 3000.0;
  if (a < split) {
    const double end = std::min(b, split);
    total += simpson(f, a, end, 2 * std::max(1, int(std::ceil((end - a) / 4.0))));
  }
  if (b > split) {
    const double start = std::max(a, split);
    total += simpson(f, start, b, 2 * std::max(1, int(std::ceil((b - start) / 40.0))));
  }
  return total;
}

double wavenumber_squared(double wavelength) {
  const double k = 2 * std::numbers::pi / wavelength;
  return k * k;
}

}  // namespace

ProfileIntegrals integrate_profile(const HufnagelValley& cn2, const BuftonWind& wind, double bottom, double top) {
  ProfileIntegrals r;
  r.cn2 = integrate([&](double h) { return hufnagel_valley_cn2(h, cn2); }, bottom, top);
  r.cn2_v53 = integrate([&](double h) { return hufnagel_valley_cn2(h, cn2) * std::pow(bufton_wind(h, wind), 5.0 / 3); },
                        bottom, top);
  r.cn2_h53 = integrate([&](double h) { return hufnagel_valley_cn2(h, cn2) * std::pow(h, 5.0 / 3); }, bottom, top);
  return r;
}

double fried_parameter(double cn2_integral, double wavelength, double zenith_angle) {
  return std::pow(0.423 * wavenumber_squared(wavelength) / std::cos(zenith_angle) * cn2_integral, -3.0 / 5);
}

double greenwood_frequency(double cn2_v53_integral, double wavelength, double zenith_angle) {
  return std::pow(0.102 * wavenumber_squared(wavelength) / std::cos(zenith_angle) * cn2_v53_integral, 3.0 / 5);
}

double isoplanatic_angle(double cn2_h53_integral, double wavelength, double zenith_angle) {
  return std::pow(2.914 * wavenumber_squared(wavelength) * std::pow(std::cos(zenith_angle), -8.0 / 3) * cn2_h53_integral,
                  -3.0 / 5);
}

std::vector<TurbulenceLayer> profile_layers(int count, const HufnagelValley& cn2, const BuftonWind& wind, double top) {
  if (count < 1 || count > 16) throw InputError("profile_layers: count must be in [1, 16], got " + std::to_string(count));
  std::vector<TurbulenceLayer> layers;
  double bottom = 0, total = 0;
  for (int i = 0; i < count; ++i) {
    const double upper = top / std::pow(2.0, count - 1 - i);
    const ProfileIntegrals bin = integrate_profile(cn2, wind, bottom, upper);
    const double cn2_h = integrate([&](double h) { return hufnagel_valley_cn2(h, cn2) * h; }, bottom, upper);
    layers.push_back({cn2_h / bin.cn2, bin.cn2, std::pow(bin.cn2_v53 / bin.cn2, 3.0 / 5)});
    total += bin.cn2;
    bottom = upper;
  }
  for (TurbulenceLayer& l : layers) l.fraction /= total;  // the bins' own sum: the fractions add up to 1
  return layers;
}

}  // namespace sapps
