#pragma once
// Whether a path names a regular file, without throwing: std::filesystem::is_regular_file(path)
// throws for a name the system refuses (longer than NAME_MAX, a component that is a file), and a
// loader must turn every such name into its own "no such file" error instead.
#include <filesystem>
#include <system_error>

namespace sapps {

inline bool names_regular_file(const std::filesystem::path& path) {
  std::error_code ec;
  return std::filesystem::is_regular_file(path, ec);
}

}  // namespace sapps
