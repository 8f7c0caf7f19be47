#pragma once
// Vertical profiles of the turbulence strength Cn²(h) and of the wind speed v(h), and what a slant
// path through them gives: the Fried parameter, the Greenwood frequency, the isoplanatic angle, and
// a few frozen-flow layers that stand for the whole profile. h is the altitude above the ground
// station (m); ζ the zenith angle; Cn² in m^(-2/3).
//
//   Hufnagel–Valley:  Cn²(h) = 0.00594 (w/27)² (1e-5 h)^10 e^(−h/1000) + 2.7e-16 e^(−h/1500) + A e^(−h/100)
//                     HV 5/7: A = 1.7e-14, w = 21 m/s (r0 ≈ 5 cm and θ0 ≈ 7 µrad at 0.5 µm, zenith)
//   Bufton wind:      v(h) = v_ground + v_peak e^(−((h − h_peak)/width)²)   (5, 30, 9400 m, 4800 m)
//   r0  = (0.423 k² sec ζ ∫ Cn² dh)^(−3/5)
//   f_G = (0.102 k² sec ζ ∫ Cn² v^(5/3) dh)^(3/5)        (one layer: 0.426 v / r0, the textbook 0.427)
//   θ0  = (2.914 k² sec^(8/3) ζ ∫ Cn² h^(5/3) dh)^(−3/5)
// with k = 2π/λ (Hardy, "Adaptive Optics for Astronomical Telescopes", §3.5; Andrews & Phillips).
#include <vector>

namespace sapps {

struct HufnagelValley {
  double ground = 1.7e-14;  // A, m^(-2/3): the ground layer's strength (HV 5/7)
  double wind_rms = 21.0;   // w, m/s: the rms high-altitude wind (HV 5/7)
};
double hufnagel_valley_cn2(double h, const HufnagelValley& p = {});
// ∫_0^∞ Cn² dh in closed form (each term integrates to a Gamma function).
double hufnagel_valley_integral(const HufnagelValley& p = {});

struct BuftonWind {
  double ground = 5.0;            // m/s
  double peak = 30.0;             // m/s above ground, at the jet stream
  double peak_altitude = 9400.0;  // m
  double peak_width = 4800.0;     // m
};
double bufton_wind(double h, const BuftonWind& p = {});

// A frozen-flow layer: its altitude, its share of ∫ Cn² dh, and its wind speed.
struct TurbulenceLayer {
  double altitude = 0;  // m, the Cn²-weighted mean altitude of its bin
  double fraction = 1;  // of the whole ∫ Cn² dh; the layers' fractions sum to 1
  double speed = 0;     // m/s, (∫ Cn² v^(5/3) / ∫ Cn²)^(3/5) over its bin: it keeps the bin's share of f_G
  double direction = 0; // rad: its flow turned from the reference's, +x → +y (set by the env's config, not the profile)
};

// The profile (HV, Bufton) integrated along the vertical up to top (m), by composite Simpson on a grid
// fine enough for the 100 m ground layer.
struct ProfileIntegrals {
  double cn2 = 0;            // ∫ Cn² dh
  double cn2_v53 = 0;        // ∫ Cn² v^(5/3) dh
  double cn2_h53 = 0;        // ∫ Cn² h^(5/3) dh
};
ProfileIntegrals integrate_profile(const HufnagelValley& cn2, const BuftonWind& wind, double bottom = 0,
                                   double top = 30000.0);

double fried_parameter(double cn2_integral, double wavelength, double zenith_angle);
double greenwood_frequency(double cn2_v53_integral, double wavelength, double zenith_angle);
double isoplanatic_angle(double cn2_h53_integral, double wavelength, double zenith_angle);

// `count` layers for the profile: octave bins [0, top/2^(count−1)], …, [top/4, top/2], [top/2, top]
// (finer near the ground, where most of Cn² is), each one layer as TurbulenceLayer says. Together
// they keep the profile's ∫ Cn² dh (hence r0) and ∫ Cn² v^(5/3) dh (hence f_G) exactly.
std::vector<TurbulenceLayer> profile_layers(int count, const HufnagelValley& cn2, const BuftonWind& wind,
                                            double top = 30000.0);

}  // namespace sapps
