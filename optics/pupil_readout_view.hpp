#pragma once
// What the readout kernels see of a PupilReadout: plain pointers and sizes, plus caller-owned
// scratch, so that the kernel translation units (compiled for different instruction sets)
// instantiate no library templates that another unit could share.
#include <complex>

namespace sapps {

template <typename Real>
struct DenseKernelView {
  int cls;                       // parity class 0 ee, 1 oe, 2 eo, 3 oo
  int overlap;                   // output index
  std::complex<double> factor;   // constant multiplying Σ_q R(q) E_cls(q)
  const Real* weights;           // padded quadrant layout
};

template <typename Real>
struct ReadoutKernelView {
  int n = 0, half = 0, degree = 0, num_dense = 0, nux = 0, nvy = 0;
  int u_zero = -1;  // the u with |x| = 0 (its sin table is zero: odd-in-x classes vanish), or -1
  double screen_scale = 1;
  const int* row_len = nullptr;
  const int* row_offset = nullptr;
  const Real* mask = nullptr;
  const DenseKernelView<Real>* dense = nullptr;
  const Real *tx_cos = nullptr, *tx_sin = nullptr;  // [u][col], padded rows
  const Real* ty8 = nullptr;  // [v][row][k]: cos(v y) for k < 4 (ee, oe re/im), sin(v y) for k >= 4 (eo, oo)
  const Real* xpow = nullptr;                       // [a][col]
  const double* ypow = nullptr;                     // [b][row]
};

template <typename Real>
struct ReadoutScratch {
  Real* fields;        // 12 x padded half-row
  double* dense_sums;  // 2 per dense kernel, zeroed
  Real* row_sums;      // [u][row][k], 8 x nux x half, zeroed
  double* sample_sums; // 2 x 4 x nux x nvy
};

enum class ReadoutIsa { avx2, avx512 };
// AVX-512 when the CPU has F, VL, DQ and BW and SAPPS_READOUT_ISA is not "avx2"; else AVX2.
ReadoutIsa readout_isa();
// Forces a kernel (tests compare both); returns the previous choice.
ReadoutIsa set_readout_isa(ReadoutIsa isa);

namespace avx2 {
void readout_kernel_entry(const ReadoutKernelView<float>&, const float*, const float*, const double*, const ReadoutScratch<float>&);
void readout_kernel_entry(const ReadoutKernelView<double>&, const double*, const double*, const double*, const ReadoutScratch<double>&);
}  // namespace avx2
namespace avx512 {
void readout_kernel_entry(const ReadoutKernelView<float>&, const float*, const float*, const double*, const ReadoutScratch<float>&);
void readout_kernel_entry(const ReadoutKernelView<double>&, const double*, const double*, const double*, const ReadoutScratch<double>&);
}  // namespace avx512

}  // namespace sapps
