#include "exp/run_folder.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"

namespace sapps {

namespace fs = std::filesystem;

bool create_output_folder(const std::string& path, const std::string& option) {
  if (path.empty()) throw InputError(option + ": an empty path is not a folder");
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (fs::exists(st)) {
    if (!fs::is_directory(st)) throw InputError(option + " " + path + ": exists and is not a folder");
    return false;
  }
  if (!fs::create_directories(path, ec) || ec) {
    // Name the nearest ancestor that is in the way when it is a file.
    for (fs::path p = fs::path(path).parent_path(); !p.empty() && p != p.root_path(); p = p.parent_path())
      if (fs::exists(p) && !fs::is_directory(p))
        throw InputError(option + " " + path + ": " + p.string() + " is a file, not a folder");
    throw InputError(option + " " + path + ": cannot create the folder: " + (ec ? ec.message() : "unknown reason"));
  }
  return true;
}

RunFolderLock::RunFolderLock(const std::string& folder) {
  const std::string path = folder + "/.lock";
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw InputError(folder + ": cannot create the run's lock file: " + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    std::string holder;
    std::ifstream(path) >> holder;
    ::close(fd_);
    fd_ = -1;
    if (err == EWOULDBLOCK)
      throw InputError(folder + ": another sapps process" + (holder.empty() ? "" : " (pid " + holder + ")") +
                       " is running in this folder; wait for it or use another --out");
    throw InputError(folder + ": cannot lock the run folder: " + std::strerror(err));
  }
  // The holder's pid, for the message above; the lock itself is the flock, not this text.
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) == 0 && ::pwrite(fd_, pid.data(), pid.size(), 0) < 0) {
    // Only the message loses the pid.
  }
}

RunFolderLock::~RunFolderLock() {
  if (fd_ >= 0) ::close(fd_);  // closing drops the flock
}

FreshFolderGuard::FreshFolderGuard(std::string folder, bool created) : folder_(std::move(folder)), created_(created) {
  if (created_) return;
  std::error_code ec;
  for (const char* f : {"config.toml", "metrics.csv", "metrics.jsonl", "events.out.tfevents.sapps", "replay.bin",
                        "checkpoint.pt", "result.json"})
    if (!fs::exists(fs::path(folder_) / f, ec)) new_files_.push_back((fs::path(folder_) / f).string());
}

FreshFolderGuard::~FreshFolderGuard() {
  if (!armed_) return;
  std::error_code ec;
  if (created_) {
    fs::remove_all(folder_, ec);
    return;
  }
  for (const auto& f : new_files_) fs::remove(f, ec);
}

}  // namespace sapps
