#pragma once
// The transport under the plant protocol (docs/plant-protocol.md): lines of text to and from an
// external plant, over a child process's stdin/stdout or a TCP connection. Every read and write
// has a deadline; nothing here blocks forever, and a plant that dies cannot kill sapps by SIGPIPE
// (pipe writes block SIGPIPE for the calling thread, socket writes use MSG_NOSIGNAL).
#include <sys/types.h>

#include <string>
#include <vector>

#include "core/error.hpp"

namespace sapps {

// The plant link failed: a timeout, EOF (the plant died or hung up), a write error, a malformed or
// unexpected reply, a protocol version mismatch, or the plant refused a command.
class PlantError : public Error {
 public:
  using Error::Error;
};

class PlantLink {
 public:
  // Starts argv[0] (searched on PATH) with its stdin and stdout connected to this link; its stderr
  // is sapps's stderr. Throws PlantError if it cannot be started.
  static PlantLink spawn(const std::vector<std::string>& argv);
  // Connects to host:port (TCP, Nagle off: one small message per control period).
  static PlantLink connect(const std::string& host, int port, double timeout_s);

  PlantLink(PlantLink&& other) noexcept;
  PlantLink& operator=(PlantLink&& other) = delete;
  PlantLink(const PlantLink&) = delete;
  ~PlantLink();  // close(2.0)

  // Sends `line` plus '\n'. Throws PlantError on timeout or a broken link (then up() is false).
  void write_line(const std::string& line, double timeout_s);
  // The next line without its '\n'. Throws PlantError on timeout, EOF or a line over 1 MiB.
  std::string read_line(double timeout_s);

  // False once the plant hung up or a write failed: nothing more can be sent.
  bool up() const { return up_; }
  // "child 1234 (python3 tools/plant_bridge.py)" or "tcp 127.0.0.1:5555".
  const std::string& name() const { return name_; }
  // For a child: how it ended ("exited with code 3", "killed by signal 9"), waiting up to wait_s
  // for it; "" while it runs or for TCP.
  std::string exit_status(double wait_s);
  // Closes our ends. A child gets grace_s to exit on its own (it sees EOF), then SIGTERM, then
  // SIGKILL; it is always reaped.
  void close(double grace_s);

 private:
  PlantLink() = default;
  int read_fd_ = -1, write_fd_ = -1;  // the same socket for TCP
  bool socket_ = false;
  pid_t pid_ = -1;
  int wait_status_ = 0;
  bool reaped_ = false;
  bool up_ = false;
  std::string name_;
  std::string buffer_;  // bytes read past the last line
};

}  // namespace sapps
