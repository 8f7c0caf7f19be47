#pragma once
// The output folder of a run: created with a clear error when the path cannot be a folder, held by
// one process at a time (an flock on RUN/.lock: the kernel drops it when the process ends, however
// it ends, so a stale lock cannot block a later run), and removed again when a run is refused or
// fails before it has written anything resumable.
#include <string>
#include <vector>

namespace sapps {

// Creates `path` (and its parents) as a folder; InputError naming `option` and the reason when it
// cannot be one (empty, an existing file, under a file, on a read-only or virtual filesystem).
// Returns whether the folder was created by this call.
bool create_output_folder(const std::string& path, const std::string& option);

class RunFolderLock {
 public:
  // Takes RUN/.lock without waiting; InputError when another process holds it (its pid is named).
  explicit RunFolderLock(const std::string& folder);
  ~RunFolderLock();
  RunFolderLock(const RunFolderLock&) = delete;
  RunFolderLock& operator=(const RunFolderLock&) = delete;

 private:
  int fd_ = -1;
};

// Removes what a run refused at its start leaves behind: the whole folder when this run created
// it, else only the run files that were not there when the guard was made (never anything a user
// or another run keeps there). Make it after taking the folder's lock. No-op once disarmed (the
// run got far enough to be resumed or reported).
class FreshFolderGuard {
 public:
  FreshFolderGuard(std::string folder, bool created);
  ~FreshFolderGuard();
  void disarm() { armed_ = false; }
  FreshFolderGuard(const FreshFolderGuard&) = delete;
  FreshFolderGuard& operator=(const FreshFolderGuard&) = delete;

 private:
  std::string folder_;
  bool created_;
  bool armed_ = true;
  std::vector<std::string> new_files_;  // run files absent at construction
};

}  // namespace sapps
