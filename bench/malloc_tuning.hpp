#pragma once
// Included by every benchmark program: the allocator settings of the sapps programs (apps/main.cpp),
// so that benchmarks measure what users run.
#include <malloc.h>

namespace sapps::bench {
inline const bool kMallocTuned = [] {
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  return true;
}();
}  // namespace sapps::bench
