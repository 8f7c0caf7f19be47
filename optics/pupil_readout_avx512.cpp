// The readout kernel and its entry points compiled for AVX512 (16 float lanes); called only when the CPU has it (readout_isa()).
#define SAPPS_READOUT_NS avx512
#define SAPPS_READOUT_LANES 16
#include "optics/pupil_readout_kernel.hpp"
