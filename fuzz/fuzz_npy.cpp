// libFuzzer target: any bytes given to the .npy reader (core/npy.cpp) either parse, or are refused
// with FileError; nothing crashes or reads out of bounds. What parses is consistent: as many values
// as the shape says.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "core/error.hpp"
#include "core/npy.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const sapps::NpyArray a = sapps::parse_npy(std::string(reinterpret_cast<const char*>(data), size), "fuzz.npy");
    size_t count = 1;
    for (const int64_t d : a.shape) count *= size_t(d);
    if (count != a.data.size()) std::abort();
  } catch (const sapps::FileError&) {
  }
  return 0;
}
