#include "optics/lenslet_fresnel.hpp"

#include <fftw3.h>

#include <cmath>
#include <mutex>
#include <string>

#include "core/aligned.hpp"
#include "core/error.hpp"
#include "optics/static_screen.hpp"  // fftw_planner_mutex

namespace sapps {

namespace {

using Complex = std::complex<double>;

// Per-thread work arrays, 64-byte aligned as the planning arrays were (FFTW's new-array execute
// needs the same alignment). rows: n × 2n; cols: 2n × n.
struct FresnelScratch {
  AlignedVector<Complex> rows, cols;
};
FresnelScratch& scratch(int n) {
  thread_local FresnelScratch s;
  const size_t size = size_t(2) * n * n;
  if (s.rows.size() != size) s.rows.assign(size, Complex(0)), s.cols.assign(size, Complex(0));
  return s;
}

fftw_complex* fc(Complex* p) { return reinterpret_cast<fftw_complex*>(p); }

}  // namespace

LensletFresnelPropagator::LensletFresnelPropagator(int n, double pixel, double wavelength, double focal,
                                                   const std::vector<double>& lens_distance)
    : n_(n) {
  if (n < 1 || int(lens_distance.size()) != n || !(pixel > 0) || !(wavelength > 0) || !(focal > 0))
    throw InputError("LensletFresnelPropagator: bad grid or optics");
  const double k = 2 * M_PI / wavelength;
  lens_.resize(size_t(n));
  for (int i = 0; i < n; ++i) lens_[size_t(i)] = std::polar(1.0, -k * lens_distance[size_t(i)] * lens_distance[size_t(i)] / (2 * focal));
  // Frequencies of the padded grid (2n samples, FFT order), angular: u_j = du·j for j < n, du·(j − 2n) after.
  const int m = 2 * n;
  const double du = 2 * M_PI / (m * pixel);
  filter_.resize(size_t(m));
  const auto h = [&](double u) { return std::polar(1.0, -focal * u * u / (2 * k)); };
  for (int j = 0; j < m; ++j) {
    const double u = du * (j < n ? j : j - m);
    filter_[size_t(j)] = 0.5 * (h(u - du / 4) + h(u + du / 4)) / double(m);  // and the inverse FFT's 1/(2n)
  }
  std::lock_guard<std::mutex> lock(fftw_planner_mutex());
  FresnelScratch& s = scratch(n);
  const int len[1] = {m};
  rows_fwd_ = fftw_plan_many_dft(1, len, n, fc(s.rows.data()), nullptr, 1, m, fc(s.rows.data()), nullptr, 1, m, FFTW_FORWARD,
                                 FFTW_ESTIMATE);
  rows_bwd_ = fftw_plan_many_dft(1, len, n, fc(s.rows.data()), nullptr, 1, m, fc(s.rows.data()), nullptr, 1, m, FFTW_BACKWARD,
                                 FFTW_ESTIMATE);
  cols_fwd_ = fftw_plan_many_dft(1, len, n, fc(s.cols.data()), nullptr, n, 1, fc(s.cols.data()), nullptr, n, 1, FFTW_FORWARD,
                                 FFTW_ESTIMATE);
  cols_bwd_ = fftw_plan_many_dft(1, len, n, fc(s.cols.data()), nullptr, n, 1, fc(s.cols.data()), nullptr, n, 1, FFTW_BACKWARD,
                                 FFTW_ESTIMATE);
  if (!rows_fwd_ || !rows_bwd_ || !cols_fwd_ || !cols_bwd_)
    throw Error("LensletFresnelPropagator: FFTW planning failed for n = " + std::to_string(n));
}

LensletFresnelPropagator::~LensletFresnelPropagator() {
  std::lock_guard<std::mutex> lock(fftw_planner_mutex());
  for (void* p : {rows_fwd_, rows_bwd_, cols_fwd_, cols_bwd_})
    if (p) fftw_destroy_plan(static_cast<fftw_plan>(p));
}

void LensletFresnelPropagator::intensity(const double* phase, const double* amp, double* out) const {
  const int n = n_, m = 2 * n;
  FresnelScratch& s = scratch(n);
  Complex* rows = s.rows.data();
  Complex* cols = s.cols.data();
  // Rows: field × lens phase into the first n samples of each padded row.
  for (int y = 0; y < n; ++y) {
    Complex* r = rows + size_t(y) * m;
    const double* ph = phase + size_t(y) * n;
    const double* a = amp + size_t(y) * n;
    const Complex ly = lens_[size_t(y)];
    for (int x = 0; x < n; ++x) r[x] = a[x] == 0 ? Complex(0) : a[x] * std::polar(1.0, ph[x]) * (lens_[size_t(x)] * ly);
    for (int x = n; x < m; ++x) r[x] = 0;
  }
  fftw_execute_dft(static_cast<fftw_plan>(rows_fwd_), fc(rows), fc(rows));
  for (int y = 0; y < n; ++y) {
    Complex* r = rows + size_t(y) * m;
    for (int j = 0; j < m; ++j) r[j] *= filter_[size_t(j)];
  }
  fftw_execute_dft(static_cast<fftw_plan>(rows_bwd_), fc(rows), fc(rows));
  // Columns: the rows' central window (their first n samples) into the first n rows of the padded columns.
  for (int y = 0; y < n; ++y) {
    const Complex* r = rows + size_t(y) * m;
    Complex* c = cols + size_t(y) * n;
    for (int x = 0; x < n; ++x) c[x] = r[x];
  }
  std::fill(cols + size_t(n) * n, cols + size_t(m) * n, Complex(0));
  fftw_execute_dft(static_cast<fftw_plan>(cols_fwd_), fc(cols), fc(cols));
  for (int j = 0; j < m; ++j) {
    Complex* c = cols + size_t(j) * n;
    const Complex f = filter_[size_t(j)];
    for (int x = 0; x < n; ++x) c[x] *= f;
  }
  fftw_execute_dft(static_cast<fftw_plan>(cols_bwd_), fc(cols), fc(cols));
  for (size_t p = 0; p < size_t(n) * n; ++p) out[p] = std::norm(cols[p]);
}

}  // namespace sapps
