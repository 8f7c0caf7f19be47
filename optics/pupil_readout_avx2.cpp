// The readout kernel compiled for AVX2 (8 float lanes).
#define SAPPS_READOUT_NS avx2
#define SAPPS_READOUT_LANES 8
#include "optics/pupil_readout_kernel.hpp"

namespace sapps::avx2 {

void readout_kernel_entry(const ReadoutKernelView<float>& v, const float* screen, const float* extra, const double* poly,
                          const ReadoutScratch<float>& s) {
  readout_kernel<float>(v, screen, extra, poly, s);
}
void readout_kernel_entry(const ReadoutKernelView<double>& v, const double* screen, const double* extra, const double* poly,
                          const ReadoutScratch<double>& s) {
  readout_kernel<double>(v, screen, extra, poly, s);
}

}  // namespace sapps::avx2
