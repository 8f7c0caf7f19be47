#pragma once
#include <string>

namespace sapps {

// Writes `bytes` to `path` so that readers see either the old file or the whole new one:
// write to a temporary file beside it, fsync, then rename over the target.
void write_file_atomically(const std::string& path, const std::string& bytes);

}  // namespace sapps
