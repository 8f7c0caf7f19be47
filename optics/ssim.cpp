#include "optics/ssim.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.hpp"

namespace sapps {

namespace {

void check_common(const double* x, const double* y, double data_range, const SsimParams& p) {
  if (!x || !y) throw InputError("ssim: null image pointer");
  if (!(data_range > 0) || !std::isfinite(data_range))
    throw InputError("ssim: data_range must be finite and > 0, got " + std::to_string(data_range));
  if (p.win_size < 3 || p.win_size % 2 == 0)
    throw InputError("ssim: win_size must be odd and >= 3, got " + std::to_string(p.win_size));
  if (!(p.k1 > 0) || !(p.k2 > 0)) throw InputError("ssim: K1 and K2 must be > 0");
}

// SSIM index of one window from its raw sums (over NP samples).
double ssim_of_sums(double sx, double sy, double sxx, double syy, double sxy, double np,
                    double c1, double c2) {
  // Divide (not multiply by 1/np): exact sums then give correctly rounded means.
  const double ux = sx / np, uy = sy / np;
  const double cov_norm = np / (np - 1.0);  // skimage's use_sample_covariance=True
  // E[x²] - E[x]², as skimage computes it (uxx - ux * ux).
  const double vx = cov_norm * (sxx / np - ux * ux);
  const double vy = cov_norm * (syy / np - uy * uy);
  const double vxy = cov_norm * (sxy / np - ux * uy);
  const double a1 = 2 * ux * uy + c1, a2 = 2 * vxy + c2;
  const double b1 = ux * ux + uy * uy + c1, b2 = vx + vy + c2;
  return (a1 * a2) / (b1 * b2);
}

}  // namespace

int ssim_window(int min_extent, const SsimParams& params) {
  if (params.win_size < 3 || params.win_size % 2 == 0)
    throw InputError("ssim: win_size must be odd and >= 3, got " + std::to_string(params.win_size));
  if (min_extent >= params.win_size) return params.win_size;
  if (!params.shrink_window)
    throw InputError("ssim: win_size " + std::to_string(params.win_size) +
                     " exceeds the image extent " + std::to_string(min_extent));
  const int win = (min_extent % 2 == 1) ? min_extent : min_extent - 1;
  if (win < 3)
    throw InputError("ssim: image extent " + std::to_string(min_extent) +
                     " is too small (needs at least 3 samples)");
  return win;
}

double ssim_2d(const double* x, const double* y, int rows, int cols, double data_range,
               const SsimParams& params) {
  check_common(x, y, data_range, params);
  if (rows <= 0 || cols <= 0) throw InputError("ssim_2d: image size must be positive");
  const int win = ssim_window(std::min(rows, cols), params);
  const int pad = (win - 1) / 2;
  const double c1 = (params.k1 * data_range) * (params.k1 * data_range);
  const double c2 = (params.k2 * data_range) * (params.k2 * data_range);
  const double np = double(win) * win;

  // Direct window sums at each valid centre: the images here are small (5x5 to 240x240),
  // and the direct sum avoids the cancellation of running sums.
  double total = 0;
  for (int r = pad; r < rows - pad; ++r) {
    for (int c = pad; c < cols - pad; ++c) {
      double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
      for (int i = r - pad; i <= r + pad; ++i) {
        const double* xr = x + size_t(i) * cols;
        const double* yr = y + size_t(i) * cols;
        for (int j = c - pad; j <= c + pad; ++j) {
          const double a = xr[j], b = yr[j];
          sx += a; sy += b; sxx += a * a; syy += b * b; sxy += a * b;
        }
      }
      total += ssim_of_sums(sx, sy, sxx, syy, sxy, np, c1, c2);
    }
  }
  const double count = double(rows - 2 * pad) * double(cols - 2 * pad);
  return total / count;
}

double ssim_1d(const double* x, const double* y, int n, double data_range,
               const SsimParams& params) {
  check_common(x, y, data_range, params);
  if (n <= 0) throw InputError("ssim_1d: signal length must be positive");
  const int win = ssim_window(n, params);
  const int pad = (win - 1) / 2;
  const double c1 = (params.k1 * data_range) * (params.k1 * data_range);
  const double c2 = (params.k2 * data_range) * (params.k2 * data_range);
  double total = 0;
  for (int c = pad; c < n - pad; ++c) {
    double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
    for (int j = c - pad; j <= c + pad; ++j) {
      const double a = x[j], b = y[j];
      sx += a; sy += b; sxx += a * a; syy += b * b; sxy += a * b;
    }
    total += ssim_of_sums(sx, sy, sxx, syy, sxy, double(win), c1, c2);
  }
  return total / double(n - 2 * pad);
}

double thesis_ssim(const double* focal_power_25) {
  double ref[25] = {};
  ref[12] = kThesisSsimDataRange;
  SsimParams p;  // window 7, skimage defaults; 25 >= 7 so no shrinking happens
  return ssim_1d(focal_power_25, ref, 25, kThesisSsimDataRange, p);
}

}  // namespace sapps
