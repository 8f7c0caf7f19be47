#pragma once
// Strehl ratio estimators.
//
// (a) Focal-plane definition of the reference environment (A§9, 'strehl_ratio' reward):
//       SR = I(p) / (max(I_ref) * s),  p = argmax(I_ref)
//     where I_ref is the unaberrated PSF (total power 1 in the reference) and s scales it to the
//     power of the aberrated wavefront (3.9e12 in the reference). The reference's argmax is the
//     origin pixel of the focal grid, so this is "the aberrated intensity at the origin over the
//     unaberrated peak". The reference's reward is 100 * SR - 100; these functions return the
//     fraction, not the percentage. The argmax is found once (StrehlReference) and reused.
// (b) Maréchal approximation SR ≈ exp(-σ²), σ² the piston-removed variance (radians²) of the
//     residual phase over the aperture pixels (population variance: mean over the pixels).
#include <vector>

namespace sapps {

// The unaberrated peak, precomputed once.
struct StrehlReference {
  int peak_index = -1;    // first index of the maximum (numpy argmax)
  double peak_value = 0;  // I_ref at that index
};

// Finds the peak of the unaberrated intensity I_ref (n samples). Throws InputError if n <= 0,
// a value is not finite, or the peak is not > 0.
StrehlReference make_strehl_reference(const double* reference_intensity, int n);

// SR = intensity[peak_index] / (peak_value * reference_power_scale).
double strehl_ratio(const double* intensity, const StrehlReference& ref,
                    double reference_power_scale = 1.0);

// Indices of the pixels where mask > 0.5 (a binary aperture as circular_aperture returns).
std::vector<int> mask_pixels(const std::vector<double>& mask);

// Piston-removed variance of `phase` over the listed pixels: mean((φ - mean φ)²).
double piston_removed_variance(const double* phase, const std::vector<int>& pixels);

// Maréchal estimate exp(-σ²) from a residual phase in radians on the full grid.
double marechal_strehl(const double* phase, const std::vector<int>& aperture_pixels);

}  // namespace sapps
