#pragma once
// Square Shack–Hartmann wavefront sensor (the thesis' classical baseline, A§10): a magnifier,
// a square lenslet array, a camera in the lenslets' focal plane, optional photon noise and a
// centroid estimator. The sensor is an immutable model built once and shared (copies share it);
// noise comes from the caller's Rng and scratch memory is per thread, so const calls may run
// concurrently.
//
// Optics (reference: HCIPy 0.6 SquareShackHartmannWavefrontSensorOptics):
//  - the n×n pupil grid (extent n·δ = the pupil diameter) is magnified to n·δ·m, a pure rescaling:
//    the camera pixel is δ·m and the field is multiplied by 1/m (power conserved);
//  - `lenslets` across that extent: pitch p = n·δ·m / lenslets, focal length f = F·p, centres at
//    integer multiples of p (arange(−n·δ·m, n·δ·m, p)); each pixel belongs to the nearest centre
//    (square cells; an exact tie would go to the upper centre, none occurs for 240 or 128 pixels
//    with 12 or 40 lenslets). 240²/12: 169 cells with pixels (121 full 20×20, 44 half, 4 quarter);
//  - the camera has the pupil-plane pixel pitch; a pixel's value is its power (|E|²·δ_cam²).
//
// DEVIATION from the reference (optics = per_lenslet; fresnel_fft is the reference's). The reference propagates the whole lenslet plane by one Fresnel
// transfer-function FFT over f on a 2× zero-padded grid. Here each lenslet's focal-plane spot is
// the Fraunhofer integral of its own cell (lens + Fresnel over f is exactly a Fourier transform
// with kernel exp(−2πi (u−c)(x−c)/(λf)), up to a phase), evaluated as a small separable matrix
// Fourier transform from the cell's pupil pixels onto the same cell's camera pixels. Light that
// would spill into neighbouring cells is dropped, and nothing leaks in from neighbours (for the
// thesis numbers λf/δ_cam² = 72 samples per period, a 3.6-px spot in a 20-px cell: an unaberrated
// full cell keeps 94% of its light, and the centroid gain of a small tilt is 0.968, 0.933 at worst
// on the partly lit valid cells). The kernels are precomputed; only the valid lenslets are
// propagated at run time. Cells symmetric about their centre use a folded (cos/sin) kernel with
// 4× fewer operations.
//
// Estimator: for each valid lenslet, centroid = Σ(I·x)/ΣI − x_centre (and y), with 1e-10 added to
// every pixel as the reference does in its loop (not in its calibration frames: fresnel_fft follows
// that, per_lenslet adds it everywhere); slopes = [all x; all y] in metres on the camera, minus the
// reference slopes of the unaberrated 1-photon frame. Valid lenslets: reference flux > 0.5 × the
// largest (109 on 240²/12, as the reference).
//
// Photon noise: the frame holds Poisson counts with mean photons·(fraction of power per pixel).
// The centroid needs only N = ΣI, X = ΣI·x, Y = ΣI·y per lenslet; for a lenslet whose expected
// count is at least `gaussian_threshold`, (N, X, Y) is drawn from its exact joint Gaussian law
// (mean Σλ(1, x, y), covariance Σλ·(1, x, y)(1, x, y)ᵀ: the sum of independent Poissons; 3
// normals per lenslet), else each pixel is drawn with Rng::poisson. Draws go in a fixed lenslet
// order, so a seed fixes the result. The reference's per-pixel rounding is not modelled.
//
// Precision and speed: the double overloads compute in float64 (reference path), the float ones
// in float32 (about 2× faster, slopes within ~1e-6 px of float64). Fastest: build the phase only
// at packed_pixels() (e.g. packed mode matrix × commands + packed atmosphere) and call
// measure_packed(float*). Measured on the 2-core dev VM (2.1 GHz EPYC), 240²/12: float packed
// ~100 µs, float full grid ~120 µs, double ~250 µs.
#include <memory>
#include <vector>

#include <Eigen/Dense>

#include "core/rng.hpp"
#include "optics/grid.hpp"

namespace sapps {

// How the spots are formed. fresnel_fft: the reference's own optics (HCIPy 0.6), the lenslet array's
// phase on the whole magnified pupil and one Fresnel transfer-function propagation over f by FFT on a
// 2× zero-padded grid (optics/lenslet_fresnel.hpp): light spills between cells as in the reference;
// float64 whatever the input's precision, packed input = the full grid, ~10× the per-lenslet model's
// time. per_lenslet: each cell's Fraunhofer spot on its own pixels (the DEVIATION above).
enum class ShackHartmannOptics { fresnel_fft, per_lenslet };

struct ShackHartmannParams {
  int lenslets = 12;              // lenslets across the magnified pupil
  double f_number = 50;           // lenslet focal length / pitch
  double magnification = 0.01;    // pupil → lenslet plane
  double wavelength = 1.5e-6;     // metres
  double star_magnitude = -5;     // photon flux 3.9e10·10^(−m/2.5) photons/s over the pupil
  double frame_time = 1e-4;       // seconds (the loop's Δt); a default for callers
  bool photon_noise = true;       // when false, measure() ignores the Rng
  double gaussian_threshold = 1e4;  // expected counts per lenslet above which (N, X, Y) is drawn jointly Gaussian
  ShackHartmannOptics optics = ShackHartmannOptics::per_lenslet;

  // Throws ConfigError naming the field if a value is out of range.
  void validate() const;
};

// A lenslet whose cell holds at least one pupil pixel.
struct ShackHartmannLenslet {
  double cx = 0, cy = 0;        // centre on the magnified plane, metres
  int x0 = 0, x1 = 0;           // its cell: pixel columns [x0, x1)
  int y0 = 0, y1 = 0;           // and rows [y0, y1)
  double reference_flux = 0;    // fraction of the input power on its camera pixels, unaberrated
  bool valid = false;           // reference_flux > 0.5 · max
};

class ShackHartmannSensor {
 public:
  static constexpr int kLanes = 8;  // lenslets processed together (one AVX register of floats)

  // `aperture` is the pupil amplitude on the full grid (binary mask or apodised); it is normalised
  // to the requested total power at each measurement. Throws InputError / ConfigError.
  ShackHartmannSensor(const Grid& pupil, const std::vector<double>& aperture, const ShackHartmannParams& params = {});

  const ShackHartmannParams& params() const;
  const Grid& pupil_grid() const;
  double pitch() const;         // metres, magnified plane
  double focal_length() const;  // metres
  double camera_pixel() const;  // metres (= δ·magnification)
  double photon_flux() const;   // photons/s of the whole pupil
  // All lenslets with pixels, rows of cells from −y to +y, x fastest (the reference's order).
  const std::vector<ShackHartmannLenslet>& lenslets() const;
  // Indices into lenslets() of the valid ones, in slope order.
  const std::vector<int>& valid_lenslets() const;
  int num_valid() const;
  int num_slopes() const { return 2 * num_valid(); }
  // Centroids of the unaberrated, noiseless frame (x then y, metres), float64 path.
  const std::vector<double>& reference_slopes() const;

  // Slopes (num_slopes() values, metres on the camera, relative to the reference) for a pupil
  // phase in radians at λ on the full n×n grid. The frame holds photon_flux()·frame_time photons
  // for the unaberrated pupil. noise = nullptr (or params.photon_noise false): noiseless.
  // The double overload computes in float64, the float overload in float32 (each subtracts the
  // reference slopes computed with its own precision, so a flat phase gives exactly 0).
  void measure(const double* phase_rad, Rng* noise, double* slopes_out, double frame_time) const;
  void measure(const float* phase_rad, Rng* noise, double* slopes_out, double frame_time) const;
  // The same with the frame's total photon count given directly (calibration uses 1, noiseless).
  void measure_photons(const double* phase_rad, Rng* noise, double* slopes_out, double photons) const;
  void measure_photons(const float* phase_rad, Rng* noise, double* slopes_out, double photons) const;

  // A calibration frame's slopes (interaction_matrix): noiseless, 1 photon; with the reference optics
  // without the 1e-10 floor, as the reference estimates its calibration frames (per_lenslet: the same
  // as measure_photons(phase, nullptr, out, 1)).
  void calibration_slopes(const double* phase_rad, double* slopes_out) const;

  // Packed input, for callers that build the phase only where the sensor reads it (fastest):
  // packed[i] = full_grid_phase[packed_pixels()[i]] (pad slots repeat a real pixel and carry no
  // light). pack() does that gather.
  int packed_size() const;
  const std::vector<int>& packed_pixels() const;
  void pack(const double* full_grid, double* packed) const;
  void pack(const double* full_grid, float* packed) const;
  void measure_packed(const double* phase_packed, Rng* noise, double* slopes_out, double photons) const;
  void measure_packed(const float* phase_packed, Rng* noise, double* slopes_out, double photons) const;

  // Noiseless camera frame (photons per pixel, full n×n grid) of every lenslet's spot on its own
  // cell, for a frame of `photons` photons; float64. For inspection and plots, not the loop.
  std::vector<double> camera_image(const double* phase_rad, double photons) const;

  struct Model;  // everything precomputed (defined in the .cpp)

 private:
  std::shared_ptr<const Model> m_;  // immutable; copies of the sensor share it
};

// Interaction-matrix column convention (A§10.3, §12 item 12).
enum class CalibrationConvention {
  reference,  // column = (s₊ − s₋)/p: twice the derivative, as HCIPy's tutorial and the thesis
  corrected,  // column = (s₊ − s₋)/(2p): the derivative
};

// Interaction matrix (num_slopes × modes) of mirror modes given as surfaces in metres on the full
// grid. Reflection doubles the phase: phase = 2·(2π/λ)·probe·surface for a probe of ±probe_m.
// Each probe is a noiseless frame of 1 photon (power 1, dt 1), as the reference's calibration.
Eigen::MatrixXd interaction_matrix(const ShackHartmannSensor& sensor, const std::vector<std::vector<double>>& mode_surfaces_m,
                                   double probe_m, CalibrationConvention convention);
// probe_m defaults to 0.01·λ.
Eigen::MatrixXd interaction_matrix(const ShackHartmannSensor& sensor, const std::vector<std::vector<double>>& mode_surfaces_m,
                                   CalibrationConvention convention = CalibrationConvention::reference);

}  // namespace sapps
