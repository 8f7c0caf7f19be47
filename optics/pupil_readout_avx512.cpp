// The readout kernel compiled for AVX512 (16 float lanes); only called when the CPU has it (readout_isa()).
#define SAPPS_READOUT_NS avx512
#define SAPPS_READOUT_LANES 16
#include "optics/pupil_readout_kernel.hpp"

namespace sapps::avx512 {

void readout_kernel_entry(const ReadoutKernelView<float>& v, const float* screen, const float* extra, const double* poly,
                          const ReadoutScratch<float>& s) {
  readout_kernel<float>(v, screen, extra, poly, s);
}
void readout_kernel_entry(const ReadoutKernelView<double>& v, const double* screen, const double* extra, const double* poly,
                          const ReadoutScratch<double>& s) {
  readout_kernel<double>(v, screen, extra, poly, s);
}

}  // namespace sapps::avx512
