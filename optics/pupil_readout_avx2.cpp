// The readout kernel and its entry points compiled for AVX2 (8 float lanes).
#define SAPPS_READOUT_NS avx2
#define SAPPS_READOUT_LANES 8
#include "optics/pupil_readout_kernel.hpp"
