// libFuzzer target: any bytes given to the teacher dataset reader (rl/teacher_dataset.cpp) either
// decode, or are refused with MalformedFileError at an offset inside the input; nothing crashes or
// reads out of bounds. What decodes is consistent: the layout rule, rows × widths values, all finite,
// and it encodes back to the same bytes (checksum aside: the fuzz build ignores a mismatch).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

#include "core/error.hpp"
#include "rl/teacher_dataset.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  try {
    const sapps::TeacherDataset d = sapps::decode_teacher_dataset(bytes, "fuzz.sds");
    if (d.stack > 0 ? d.state_dim != d.stack * (d.obs_dim + d.action_dim) : d.state_dim != d.obs_dim) std::abort();
    if (d.states.size() != size_t(d.rows()) * size_t(d.state_dim)) std::abort();
    for (float v : d.states)
      if (!std::isfinite(v)) std::abort();
    for (float v : d.labels)
      if (!std::isfinite(v)) std::abort();
    const std::string again = sapps::encode_teacher_dataset(d);
    if (again.size() != size || std::memcmp(again.data(), bytes.data(), size - 4) != 0) std::abort();
  } catch (const sapps::MalformedFileError& e) {
    if (e.offset() > size) std::abort();
  }
  return 0;
}
