#pragma once
// The per-step optics of a WSL-AO env as precomputed linear functionals of the pupil field.
//
// Every quantity the env reads (fibre mode overlaps, detector point samples) is linear in the pupil
// field E = A·exp(iφ): it is Σ_p E_p·B(p) for a fixed pupil-plane function B, obtained once by
// back-propagating the focal-plane function through the Fraunhofer kernel. The grids are symmetric,
// so the field is folded into its four parity classes over one quadrant (ee, oe, eo, oo: even/odd in
// x, then y), where every B becomes a *real* array times a constant; detector samples are separable
// and are evaluated as a row pass and a column pass. One fused loop over the quadrant's aperture
// pixels computes the phase (screen + mirror), exp(iφ) with a turn-based sincos, the folding and
// every readout. The pupil field is never stored. Exact up to rounding.
#include <complex>
#include <vector>

#include "core/aligned.hpp"
#include "optics/pupil_readout_view.hpp"
#include "optics/grid.hpp"

namespace sapps {

struct ReadoutSpec {
  Grid pupil;                       // symmetric, even n
  std::vector<double> aperture;     // mirror-symmetric mask (0/1)
  double amplitude = 1;             // field value inside the aperture
  double wavelength = 0;            // of the propagated field
  double focal_length = 0;          // of the lens in front of fibre and detector
  Grid focal;                       // symmetric grid of the fibre modes
  std::vector<std::vector<double>> focal_functions;  // real, on `focal`: overlap c_j = Σ_f E_f M_j δ_f²
  std::vector<double> sample_x, sample_y;  // point samples E(x_s, y_t) for every pair (s, t), t-major
  double screen_scale = 1;          // multiplies the screen and extra maps (e.g. λ/λ_sci for another wavelength)
  int polynomial_degree = 3;        // highest degree of the mirror surface polynomial (0 = none)
  double polynomial_radius = 1;     // the polynomial's variables are x/radius, y/radius
};

// Outputs of one evaluation: complex overlaps and sample fields, in double.
struct ReadoutResult {
  std::vector<std::complex<double>> overlaps;  // one per focal function
  std::vector<std::complex<double>> samples;   // sample_y.size() * sample_x.size(), index t * nx + s
};

template <typename Real>
class PupilReadout {
 public:
  explicit PupilReadout(const ReadoutSpec& spec);

  // Phase in turns at each pupil pixel = screen·(1/2π) + extra·(1/2π) + polynomial(x, y).
  // screen, extra: full-grid phase maps in radians (either may be null).
  // poly: (degree+1)² coefficients, poly[a*(degree+1)+b] multiplies (x/R)^a (y/R)^b, in turns (may be null).
  void evaluate(const Real* screen, const Real* extra, const double* poly, ReadoutResult& out) const;

  int num_overlaps() const { return num_overlaps_; }
  int num_samples() const { return int(sample_x_.size() * sample_y_.size()); }
  int aperture_pixels() const { return aperture_pixels_; }
  int polynomial_degree() const { return degree_; }

 private:
  struct DenseKernel {
    int cls;                          // 0 ee, 1 oe, 2 eo, 3 oo
    int overlap;                      // which output
    std::complex<double> factor;      // constant multiplying Σ_q R(q) E_cls(q)
    AlignedVector<Real> weights;      // padded quadrant layout
  };
  int n_ = 0, half_ = 0;
  double screen_scale_ = 1;
  int num_overlaps_ = 0, aperture_pixels_ = 0, degree_ = 0;
  std::vector<int> row_len_, row_offset_;  // padded length and offset of each quadrant row
  int padded_ = 0;
  AlignedVector<Real> mask_;               // 1 inside the aperture, 0 in padding
  std::vector<DenseKernel> dense_;
  std::vector<DenseKernelView<Real>> dense_views_;
  // Separable samples: distinct |x| (|y|) values and their kernels over columns (rows).
  std::vector<double> sample_x_, sample_y_;
  std::vector<int> sx_index_, sy_index_;     // sample -> distinct-abs index
  std::vector<double> sx_sign_, sy_sign_;
  int nux_ = 0, nvy_ = 0;
  int u_zero_ = -1;                          // u with |x| = 0, or -1
  AlignedVector<Real> tx_cos_, tx_sin_;      // [u][col]
  AlignedVector<Real> ty8_;                  // [v][row][k]: cos(v y) x4, sin(v y) x4
  std::complex<double> sample_factor_;
  AlignedVector<Real> xpow_;                 // [a][col] (x/R)^a
  std::vector<double> ypow_;                 // [b][row] (y/R)^b
};

extern template class PupilReadout<float>;
extern template class PupilReadout<double>;

}  // namespace sapps
