#pragma once
#include <string>

namespace sapps {

// Writes `bytes` to `path` so that readers see either the old file or the whole new one:
// write to a temporary file beside it, fsync, then rename over the target. A target that exists
// and is not a regular file (a device such as /dev/stdout or /dev/full, a pipe) is written in
// place instead: renaming over it would replace the device node with a file. A folder is refused.
void write_file_atomically(const std::string& path, const std::string& bytes);

}  // namespace sapps
