#pragma once
// The reference's Shack–Hartmann spot formation (HCIPy 0.6: MicroLensArray + FresnelPropagator, as
// SquareShackHartmannWavefrontSensorOptics chains them): on the magnified pupil grid, each pixel's
// field takes the thin-lens phase of its nearest lenslet, exp(−ik·d²/(2f)), and the whole plane is
// propagated over f with the Fresnel transfer function H(u, v) = exp(−iz(u² + v²)/(2k)) (the constant
// exp(ikz) dropped: it changes no intensity), applied by FFT on a 2× zero-padded grid whose central
// n² samples are kept, each frequency sample the mean of 2×2 sub-samples at ±δu/4. Light spills into
// neighbouring cells and beyond, as in the reference. Both the lens phase and H are separable, so the
// propagation is two passes of 1-D transforms (rows, then columns), half the work of the 2-D FFT and
// the same operator.
//
// float64 throughout; FFTW plans made once (FFTW_ESTIMATE: the same arithmetic every run) and
// executed on per-thread scratch, so const calls may run concurrently.
#include <complex>
#include <memory>
#include <vector>

namespace sapps {

class LensletFresnelPropagator {
 public:
  // An n×n grid of pitch `pixel` metres; lens_distance[k]: pixel k's signed distance (metres) along
  // an axis from its lenslet's centre (the same for x and y: square cells on a square grid).
  LensletFresnelPropagator(int n, double pixel, double wavelength, double focal, const std::vector<double>& lens_distance);
  ~LensletFresnelPropagator();
  LensletFresnelPropagator(const LensletFresnelPropagator&) = delete;
  LensletFresnelPropagator& operator=(const LensletFresnelPropagator&) = delete;

  // out[p] = |E_f[p]|² on the camera (the same grid), for the pupil field amp[p]·exp(i·phase[p]);
  // in the units of |amp|² (the discrete propagation keeps Σ|E|² but for what leaves the window).
  void intensity(const double* phase, const double* amp, double* out) const;

  int n() const { return n_; }

 private:
  int n_;
  std::vector<std::complex<double>> lens_;    // n: exp(−ik·d_k²/(2f)) per axis
  std::vector<std::complex<double>> filter_;  // 2n, FFT order: the sub-sampled 1-D transfer function / (2n)
  void* rows_fwd_ = nullptr;                  // fftw_plan: n rows of 2n, in place
  void* rows_bwd_ = nullptr;
  void* cols_fwd_ = nullptr;                  // n columns of 2n (stride n), in place
  void* cols_bwd_ = nullptr;
};

}  // namespace sapps
