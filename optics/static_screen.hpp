#pragma once
// Static von Kármán phase screens by the reference's multiscale spectral method (A§4.3):
//   S(x) = Re Σ_{grid 1} a_k ξ_k e^{i 2π f_k·x}  +  Re Σ_{grid 2} a_k ξ_k e^{i 2π f_k·x},
//   a_k = sqrt(Φ(f_k) Δf²), ξ_k = N(0,1) + i N(0,1),
// where grid 1 is the native FFT frequency grid of the pupil (Δf = 1/(nδ)) restricted to
// |f| >= b, and grid 2 is the same index range scaled by 1/oversampling, restricted to |f| < b,
// b = floor(n/2) Δf / oversampling. The covariance of S is Σ a_k² cos(2π f_k·r), i.e. the
// reference's screens in distribution (not in random stream).
//
// How it is evaluated (all exact in distribution):
// - grid 1, one screen (generate): one complex-to-real inverse FFT of a Hermitian spectrum
//   H_k = a_k (g + i g')/√2 per pair {k, -k} (H_k = a_k g where k = -k), g, g' ~ N(0, 1): the
//   pair's term 2 Re(H_k e^{ik·x}) has covariance a_k²·2cos(k·r), as the reference's
//   Re(a_k ξ_k e^{ik·x}) + Re(a_-k ξ_-k e^{-ik·x}). Half the normals and half the FFT of taking
//   Re of a complex FFT.
// - grid 1, two screens (generate_pair): one complex inverse FFT; Re and Im are two independent
//   screens (the weights are symmetric under f -> -f).
// - grid 2 by a real separable "matrix Fourier transform" over one quadrant of frequencies:
//   Σ_{all k} a² cos(2π f·r) = Σ_{kx,ky >= 0} m_k a² cos(2π fx rx) cos(2π fy ry) (m_k = number of
//   sign images), so S2 = E · M · Eᵀ with E = [cos(2π f_q x_j) | sin(2π f_q x_j)] (n × 2·nq) and
//   M holding 4 independent normals per quadrant frequency, weighted by sqrt(m_k) a_k.
//   The grid-2 frequencies span only ~n/(2·oversampling) cycles over the grid, so E has a low
//   numerical rank (40 of 240 at 240², oversampling 16): E = X·Y to double rounding
//   (max |E - XY| ~ 1e-15 against |E| <= 1; column-pivoted QR at construction, X = Q_r,
//   Y = R_r Πᵀ), and
//   S2 = X·(Y·M·Yᵀ)·Xᵀ costs 2·r·n·(2nq) + 2·r²·n instead of n·(2nq)² + n²·2nq multiply-adds.
//
// Units: radians at the wavelength that r0 refers to. The weights are stored for r0 = 1 m and
// scaled by r0^(-5/6) per call, so one generator serves every r0.
// Thread safety: generate*() is const and uses only per-thread scratch (one grow-only LargeBuffer
// per thread and precision); FFTW plans are made in the
// constructor under fftw_planner_mutex() (FFTW's planner is not thread-safe; new-array execute is).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <vector>

#include <Eigen/Dense>

#include "core/rng.hpp"
#include "optics/grid.hpp"

namespace sapps {

// The one lock that every FFTW plan creation/destruction in sapps should hold.
std::mutex& fftw_planner_mutex();

// Uninitialised storage for large buffers that are written soon after allocation (the screens'
// model matrices and construction scratch, an env's screen state). On this project's virtual
// machines the first touch of each fresh 4 KiB page costs ~5 µs (the page tables are shadowed by
// the host; madvise(MADV_POPULATE_WRITE) does not help), which made construction and env creation
// slower than their arithmetic. Above 1 MiB the buffer is its own 2 MiB-aligned anonymous mapping
// advised MADV_HUGEPAGE (Linux, THP in 'madvise' or 'always' mode), whose first touch costs
// ~0.1 ms per 2 MiB of recycled memory; from 256 KiB to 1 MiB it is a chunk of such a page shared
// with other buffers of its size class (kept by the process and reused when freed); below that,
// or where huge pages are unavailable, aligned operator new. Thread-safe. Copying copies the
// contents. Memory from a mapping is zero at first; from operator new or the pool it is not.
class LargeBuffer {
 public:
  LargeBuffer() = default;
  explicit LargeBuffer(std::size_t bytes);
  ~LargeBuffer();
  LargeBuffer(LargeBuffer&& o) noexcept;
  LargeBuffer& operator=(LargeBuffer&& o) noexcept;
  LargeBuffer(const LargeBuffer& o);
  LargeBuffer& operator=(const LargeBuffer& o);

  std::size_t bytes() const { return bytes_; }
  template <class T>
  T* as() const {
    return static_cast<T*>(data_);
  }

 private:
  void release();
  void* data_ = nullptr;
  std::size_t bytes_ = 0;
  std::size_t mapped_ = 0;  // length of its own mapping (over 1 MiB), else 0
  int pool_slots_ = 0;      // 256 KiB slots of a shared huge page (256 KiB - 1 MiB), else 0
};

// Fills out[0..count) with independent standard normals drawn from rng (Box-Muller on 53-bit
// uniforms, vectorised: own log and sincos_turns). Deterministic; not the stream of Rng::normal().
void fill_standard_normal(Rng& rng, double* out, std::size_t count);
void fill_standard_normal(Rng& rng, float* out, std::size_t count);

class StaticScreenGenerator {
 public:
  // measure_fft_plans: FFTW_MEASURE instead of FFTW_ESTIMATE (≈ 0.6 s more to build at 240²,
  // ≈ 0.15 ms less per double screen).
  StaticScreenGenerator(const Grid& grid, double L0, int oversampling = 16, bool measure_fft_plans = false);
  ~StaticScreenGenerator();
  StaticScreenGenerator(const StaticScreenGenerator&) = delete;
  StaticScreenGenerator& operator=(const StaticScreenGenerator&) = delete;

  // One screen, full n×n (index iy*n + ix), radians at the wavelength r0 refers to.
  void generate(Rng& rng, double r0, double* out_phase) const;
  void generate(Rng& rng, double r0, float* out_phase) const;
  // Two independent screens for little more than the price of one FFT (the low-frequency part is
  // still evaluated twice).
  void generate_pair(Rng& rng, double r0, double* out_a, double* out_b) const;
  void generate_pair(Rng& rng, double r0, float* out_a, float* out_b) const;

  const Grid& grid() const { return grid_; }
  double L0() const { return L0_; }
  int oversampling() const { return oversampling_; }
  // Rank r of the grid-2 factorisation E = X·Y, and its residual max |E - XY| (|E| <= 1).
  int low_rank() const { return rank_; }
  double low_rank_residual() const { return rank_residual_; }

  // Visits every frequency component of the generated screens with its power a_k² (rad²) at this
  // r0: f(fx, fy, power) in cycles/m. The screens' covariance is Σ power·cos(2π f·r). Lets tests
  // compute the exact expectation of any quadratic statistic of this discrete method.
  template <class F>
  void for_each_component(double r0, F&& f) const;
  // Exact expected variance and structure function of the generated screens.
  double expected_variance(double r0) const;
  double expected_structure_function(double dx, double dy, double r0) const;

 private:
  struct LowMode {
    int kx, ky;     // quadrant indices, >= 0
    double weight;  // sqrt(multiplicity · Φ(f) Δf₂²) for r0 = 1
  };
  template <class Real>
  void generate_impl(Rng& rng, double r0, Real* out_a, Real* out_b) const;
  // Adds the grid-2 part of one screen (r0^(-5/6) = scale) to out.
  template <class Real>
  void add_low_frequencies(Rng& rng, double scale, Real* out) const;
  template <class Real>
  const Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic>& low_x() const;
  template <class Real>
  const Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic>& low_y() const;

  Grid grid_;
  double L0_;
  int oversampling_;
  int n_;
  int nq_;                           // quadrant frequency indices 0..nq_-1 of grid 2
  double df_;                        // grid 1 spacing, cycles/m
  int half_;                         // n/2 + 1: columns of the Hermitian half spectrum
  // In weights_: grid 1 amplitudes a_k (r0 = 1), FFTW order [py*n + px] (n² values), then per
  // half-spectrum entry (n × half_) the weights of its real and imaginary normal (r0 = 1).
  LargeBuffer weights_;
  const double* high() const { return weights_.as<double>(); }
  const double* half_weights() const { return weights_.as<double>() + size_t(n_) * n_; }
  std::vector<int> mirrored_;        // half-spectrum entries set to the conjugate of mirrored_[i+1]
  std::vector<LowMode> low_;         // grid 2 quadrant modes with nonzero weight
  int rank_ = 0;
  double rank_residual_ = 0;
  Eigen::MatrixXd x_d_, y_d_;        // E = X·Y: n × r and r × 2nq
  Eigen::MatrixXf x_f_, y_f_;
  void* plan_d_ = nullptr;           // fftw_plan, in-place complex backward n×n (pairs)
  void* plan_f_ = nullptr;           // fftwf_plan
  void* plan_c2r_d_ = nullptr;       // fftw_plan, out-of-place complex-to-real n×n (one screen)
  void* plan_c2r_f_ = nullptr;       // fftwf_plan
};

template <class F>
void StaticScreenGenerator::for_each_component(double r0, F&& f) const {
  const double scale2 = std::pow(r0, -5.0 / 3.0);
  auto freq_index = [this](int p) { return p < (n_ + 1) / 2 ? p : p - n_; };
  for (int py = 0; py < n_; ++py)
    for (int px = 0; px < n_; ++px) {
      const double a = high()[py * n_ + px];
      if (a != 0) f(freq_index(px) * df_, freq_index(py) * df_, a * a * scale2);
    }
  // Quadrant modes stand for their m sign images (±kx, ±ky), each with power a².
  const double df2 = df_ / oversampling_;
  for (const LowMode& m : low_) {
    const int mult = (m.kx > 0 ? 2 : 1) * (m.ky > 0 ? 2 : 1);
    const double p = m.weight * m.weight / mult * scale2;
    for (int sy = -1; sy <= 1; sy += 2)
      for (int sx = -1; sx <= 1; sx += 2) {
        if ((m.kx == 0 && sx > 0) || (m.ky == 0 && sy > 0)) continue;
        f(sx * m.kx * df2, sy * m.ky * df2, p);
      }
  }
}

}  // namespace sapps
