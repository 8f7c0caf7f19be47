#pragma once
// The input of the config fuzz targets: a TOML file's text, then the --set overrides, each after a
// NUL byte (a file or a command-line argument cannot hold one, so nothing is lost by the split).
// The loaders take paths, so the text goes through a file of this process's own.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

namespace sapps::fuzz {

struct ConfigInput {
  std::string toml;
  std::vector<std::string> overrides;
};

inline ConfigInput split_config_input(const uint8_t* data, size_t size) {
  ConfigInput in;
  const std::string all(reinterpret_cast<const char*>(data), size);
  size_t nul = all.find('\0');
  in.toml = all.substr(0, nul);
  while (nul != std::string::npos) {
    const size_t next = all.find('\0', nul + 1);
    in.overrides.push_back(all.substr(nul + 1, next == std::string::npos ? std::string::npos : next - nul - 1));
    nul = next;
  }
  return in;
}

inline std::string join_config_input(const std::string& toml, const std::vector<std::string>& overrides) {
  std::string out = toml;
  for (const std::string& o : overrides) out += std::string(1, '\0') + o;
  return out;
}

// The .toml file of this process (in /dev/shm when there: no disk writes per input), removed at exit.
inline const std::string& scratch_path() {
  static const std::string path = std::string(access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp") + "/sapps-fuzz-" +
                                  std::to_string(getpid()) + ".toml";
  static const bool removed_at_exit = std::atexit([] { std::remove(scratch_path().c_str()); }) == 0;
  (void)removed_at_exit;
  return path;
}

inline void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
}

}  // namespace sapps::fuzz
