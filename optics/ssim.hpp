#pragma once
// Structural similarity (SSIM, Wang et al. 2004) with scikit-image's defaults, as
// skimage.metrics.structural_similarity computes it with gaussian_weights=False:
//   - uniform win x win window (win = 7), K1 = 0.01, K2 = 0.03, C1 = (K1 R)^2, C2 = (K2 R)^2
//     with R = data_range given by the caller;
//   - local means, variances and covariance over each window, the (co)variances multiplied by
//     the sample-covariance correction NP/(NP-1), NP = win^ndim (use_sample_covariance=True);
//   - S = (2 ux uy + C1)(2 vxy + C2) / ((ux^2 + uy^2 + C1)(vx + vy + C2)) at every pixel;
//   - the mean of S over the image cropped by pad = (win-1)/2 on every side.
// After that crop only pixels whose window lies wholly inside the image remain, so the boundary
// mode of skimage's uniform_filter (reflect) never matters and is not reproduced.
//
// Small images: skimage raises if win exceeds an image extent. With shrink_window = true (the
// default) we use instead the largest odd window that fits the smallest extent (5 for a 5x5
// image, leaving one valid pixel). With shrink_window = false we throw InputError as skimage does.
// The window must be at least 3 (a 1-sample window has no sample variance).
namespace sapps {

struct SsimParams {
  int win_size = 7;
  double k1 = 0.01;
  double k2 = 0.03;
  bool shrink_window = true;
};

// The odd window actually used for an image whose smallest extent is `min_extent`.
// Throws InputError if no window >= 3 fits, or if shrinking is needed but disabled.
int ssim_window(int min_extent, const SsimParams& params = {});

// Mean SSIM of two rows x cols images (row-major, index r * cols + c).
double ssim_2d(const double* x, const double* y, int rows, int cols, double data_range,
               const SsimParams& params = {});

// Mean SSIM of two 1-D signals of length n (skimage on 1-D arrays: window of win samples,
// NP = win).
double ssim_1d(const double* x, const double* y, int n, double data_range,
               const SsimParams& params = {});

// The reference environment's quirk (A§9): structural_similarity(focal_power, ref,
// data_range = 3.017) on the *flat* 25-vectors, i.e. a 1-D SSIM with a 7-sample window,
// where ref is 25 zeros with 3.017 at index 12. The value is computed and thrown away by the
// reference (smf_ssim reward); use it only for logging.
inline constexpr double kThesisSsimDataRange = 3.017;
double thesis_ssim(const double* focal_power_25);

}  // namespace sapps
