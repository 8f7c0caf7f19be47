#include "rl/replay_log.hpp"

#include <unistd.h>

#include <fstream>
#include <utility>

#include "core/error.hpp"

namespace sapps {

ReplayLog::ReplayLog(const std::string& path, int64_t keep_bytes) : path_(path) {
  if (keep_bytes >= 0) {
    if (::truncate(path.c_str(), keep_bytes) != 0)
      throw FileError(path + ": " + "cannot truncate the replay log to " + std::to_string(keep_bytes) + " bytes");
  }
  file_ = std::fopen(path.c_str(), keep_bytes >= 0 ? "ab" : "wb");
  if (!file_) throw FileError(path + ": " + "cannot open the replay log for writing");
}

ReplayLog::~ReplayLog() {
  if (file_) std::fclose(file_);
}

ReplayLog& ReplayLog::operator=(ReplayLog&& o) noexcept {
  std::swap(file_, o.file_);
  std::swap(path_, o.path_);
  return *this;
}

void ReplayLog::append(const std::vector<double>& actions) {
  if (!file_) return;
  if (std::fwrite(actions.data(), sizeof(double), actions.size(), file_) != actions.size())
    throw FileError(path_ + ": " + "write failed");
}

int64_t ReplayLog::sync() {
  if (!file_) return 0;
  std::fflush(file_);
  ::fsync(fileno(file_));
  return int64_t(std::ftell(file_));
}

std::vector<double> read_replay(const std::string& path, int64_t bytes) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw FileError(path + ": " + "replay log missing");
  std::vector<double> v(size_t(bytes) / sizeof(double));
  f.read(reinterpret_cast<char*>(v.data()), std::streamsize(v.size() * sizeof(double)));
  if (int64_t(f.gcount()) != bytes) throw FileError(path + ": " + "replay log shorter than the checkpoint says");
  return v;
}

}  // namespace sapps
