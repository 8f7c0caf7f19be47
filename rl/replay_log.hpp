#pragma once
// The training envs' action log of a PPO run (run folder's replay.bin): every action sent to the
// training envs, appended as float64; a resumed run replays it to rebuild the envs' states, which a
// checkpoint does not hold (rl/ppo.cpp).
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace sapps {

class ReplayLog {
 public:
  ReplayLog() = default;  // logs nothing (a run without a folder)
  // keep_bytes >= 0: a resumed run's log, cut to what its checkpoint knew about (a killed run may
  // have written more); -1: a new log.
  ReplayLog(const std::string& path, int64_t keep_bytes);
  ~ReplayLog();
  ReplayLog(const ReplayLog&) = delete;
  ReplayLog& operator=(ReplayLog&& o) noexcept;
  void append(const std::vector<double>& actions);
  int64_t sync();  // flushed and fsynced: the durable length, recorded in the checkpoint

 private:
  std::string path_;
  FILE* file_ = nullptr;
};

// The first `bytes` of a log; FileError if it is missing or shorter.
std::vector<double> read_replay(const std::string& path, int64_t bytes);

}  // namespace sapps
