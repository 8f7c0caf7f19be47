// libFuzzer target: any bytes given to the checkpoint verifier (core/zip_verify.cpp, which every
// checkpoint passes before LibTorch reads it) are either accepted or refused with FileError; nothing
// crashes, hangs or reads out of bounds, inflate included. What is accepted is consistent: every
// entry lies inside the file.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "core/error.hpp"
#include "core/zip_verify.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const auto entries = sapps::verify_zip(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.pt");
    for (const auto& e : entries)
      if (e.offset > size) std::abort();
  } catch (const sapps::FileError&) {
  }
  return 0;
}
