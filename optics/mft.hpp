#pragma once
// Matrix Fourier transform (Fraunhofer propagation through a lens of focal length f), as HCIPy's
// FraunhoferPropagator: E_out(xo, yo) = 1/(i λ f) · δ_in² · Σ_in E(x, y) · exp(-i 2π (x·xo + y·yo) / (λ f)).
// Evaluated separably. Used where a full focal image is needed (rendering, tests, calibration);
// the per-step readouts use the precomputed pupil-plane functionals of pupil_readout.hpp instead.
#include <complex>
#include <vector>

#include "optics/grid.hpp"

namespace sapps {

using cdouble = std::complex<double>;

class MatrixFourierTransform {
 public:
  MatrixFourierTransform(const Grid& in, const Grid& out, double wavelength, double focal_length);
  // in: n_in*n_in complex field; returns n_out*n_out complex field.
  std::vector<cdouble> forward(const std::vector<cdouble>& field) const;

 private:
  Grid in_, out_;
  cdouble scale_;
  std::vector<cdouble> kx_;  // kx_[o * n_in + i] = exp(-i a x_i x_o); the same matrix serves y
};

// Power of each sample |E|^2 times the output pixel area.
std::vector<double> power(const std::vector<cdouble>& field, double pixel_area);

}  // namespace sapps
