#include "optics/strehl.hpp"

#include <cmath>
#include <string>

#include "core/error.hpp"

namespace sapps {

StrehlReference make_strehl_reference(const double* reference_intensity, int n) {
  if (!reference_intensity || n <= 0)
    throw InputError("make_strehl_reference: empty reference intensity");
  StrehlReference ref;
  for (int i = 0; i < n; ++i) {
    const double v = reference_intensity[i];
    if (!std::isfinite(v))
      throw InputError("make_strehl_reference: reference intensity[" + std::to_string(i) +
                       "] is not finite");
    if (ref.peak_index < 0 || v > ref.peak_value) {  // strict '>' keeps the first maximum
      ref.peak_index = i;
      ref.peak_value = v;
    }
  }
  if (!(ref.peak_value > 0))
    throw InputError("make_strehl_reference: reference peak must be > 0");
  return ref;
}

double strehl_ratio(const double* intensity, const StrehlReference& ref,
                    double reference_power_scale) {
  if (ref.peak_index < 0 || !(ref.peak_value > 0))
    throw InputError("strehl_ratio: reference not initialised (use make_strehl_reference)");
  if (!(reference_power_scale > 0))
    throw InputError("strehl_ratio: reference_power_scale must be > 0, got " +
                     std::to_string(reference_power_scale));
  return intensity[ref.peak_index] / (ref.peak_value * reference_power_scale);
}

std::vector<int> mask_pixels(const std::vector<double>& mask) {
  std::vector<int> idx;
  for (size_t i = 0; i < mask.size(); ++i)
    if (mask[i] > 0.5) idx.push_back(int(i));
  return idx;
}

double piston_removed_variance(const double* phase, const std::vector<int>& pixels) {
  if (pixels.empty()) throw InputError("piston_removed_variance: no aperture pixels");
  // Two passes: the mean first, then the centred squares (no cancellation for large pistons).
  double mean = 0;
  for (int i : pixels) mean += phase[i];
  mean /= double(pixels.size());
  double var = 0;
  for (int i : pixels) {
    const double d = phase[i] - mean;
    var += d * d;
  }
  return var / double(pixels.size());
}

double marechal_strehl(const double* phase, const std::vector<int>& aperture_pixels) {
  return std::exp(-piston_removed_variance(phase, aperture_pixels));
}

}  // namespace sapps
