#include "envs/plant/plant_link.hpp"

#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <thread>

extern char** environ;

namespace sapps {

namespace {

constexpr size_t kMaxLine = 1 << 20;

using Clock = std::chrono::steady_clock;

Clock::time_point deadline_after(double seconds) {
  return Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}

// Milliseconds left until the deadline for poll(), rounded up, >= 0.
int ms_left(Clock::time_point deadline) {
  const double s = std::chrono::duration<double>(deadline - Clock::now()).count();
  return s <= 0 ? 0 : int(std::ceil(s * 1000));
}

std::string seconds_text(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g s", s);
  return buf;
}

std::string errno_text(int err) { return std::string(std::strerror(err)); }

// write() to a pipe with SIGPIPE blocked in this thread; a SIGPIPE raised by this write is
// consumed, so it is neither delivered now nor later (a pending one from elsewhere is left alone).
ssize_t write_no_sigpipe(int fd, const char* data, size_t n) {
  sigset_t pipe_set, old_set, pending;
  sigemptyset(&pipe_set);
  sigaddset(&pipe_set, SIGPIPE);
  sigpending(&pending);
  const bool was_pending = sigismember(&pending, SIGPIPE);
  pthread_sigmask(SIG_BLOCK, &pipe_set, &old_set);
  const ssize_t r = ::write(fd, data, n);
  const int err = errno;
  if (r < 0 && err == EPIPE && !was_pending) {
    const timespec zero{0, 0};
    sigtimedwait(&pipe_set, nullptr, &zero);
  }
  pthread_sigmask(SIG_SETMASK, &old_set, nullptr);
  errno = err;
  return r;
}

void set_nonblocking(int fd) { fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK); }

}  // namespace

PlantLink PlantLink::spawn(const std::vector<std::string>& argv) {
  if (argv.empty()) throw PlantError("plant command is empty");
  int to_child[2], from_child[2];
  if (pipe2(to_child, O_CLOEXEC) != 0) throw PlantError("pipe: " + errno_text(errno));
  if (pipe2(from_child, O_CLOEXEC) != 0) {
    const int err = errno;
    ::close(to_child[0]), ::close(to_child[1]);
    throw PlantError("pipe: " + errno_text(err));
  }
  // dup2 clears close-on-exec on 0 and 1; every other pipe end closes at exec.
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, to_child[0], 0);
  posix_spawn_file_actions_adddup2(&actions, from_child[1], 1);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(to_child[0]);
  ::close(from_child[1]);
  if (rc != 0) {
    ::close(to_child[1]), ::close(from_child[0]);
    throw PlantError("cannot start plant '" + argv[0] + "': " + errno_text(rc));
  }
  PlantLink link;
  link.write_fd_ = to_child[1];
  link.read_fd_ = from_child[0];
  set_nonblocking(link.write_fd_);
  set_nonblocking(link.read_fd_);
  link.pid_ = pid;
  link.up_ = true;
  std::string cmd;
  for (const auto& a : argv) cmd += (cmd.empty() ? "" : " ") + a;
  link.name_ = "child " + std::to_string(pid) + " (" + cmd + ")";
  return link;
}

PlantLink PlantLink::connect(const std::string& host, int port, double timeout_s) {
  const std::string where = "tcp " + host + ":" + std::to_string(port);
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  const int gai = getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &found);
  if (gai != 0) throw PlantError(where + ": " + gai_strerror(gai));
  const auto deadline = deadline_after(timeout_s);
  std::string last_error = "no address";
  int fd = -1;
  for (addrinfo* a = found; a && fd < 0; a = a->ai_next) {
    fd = ::socket(a->ai_family, a->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) {
      last_error = errno_text(errno);
      continue;
    }
    int err = 0;
    if (::connect(fd, a->ai_addr, a->ai_addrlen) != 0) {
      err = errno;
      if (err == EINPROGRESS) {
        pollfd p{fd, POLLOUT, 0};
        const int n = ::poll(&p, 1, ms_left(deadline));
        if (n == 0) {
          err = ETIMEDOUT;
        } else {
          socklen_t len = sizeof err;
          getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len);
        }
      }
    }
    if (err != 0) {
      last_error = err == ETIMEDOUT ? "no connection within " + seconds_text(timeout_s) : errno_text(err);
      ::close(fd);
      fd = -1;
    }
  }
  freeaddrinfo(found);
  if (fd < 0) throw PlantError(where + ": " + last_error);
  const int one = 1;
  setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  PlantLink link;
  link.read_fd_ = link.write_fd_ = fd;
  link.socket_ = true;
  link.up_ = true;
  link.name_ = where;
  return link;
}

PlantLink::PlantLink(PlantLink&& o) noexcept
    : read_fd_(o.read_fd_),
      write_fd_(o.write_fd_),
      socket_(o.socket_),
      pid_(o.pid_),
      wait_status_(o.wait_status_),
      reaped_(o.reaped_),
      up_(o.up_),
      name_(std::move(o.name_)),
      buffer_(std::move(o.buffer_)) {
  o.read_fd_ = o.write_fd_ = -1;
  o.pid_ = -1;
  o.up_ = false;
}

PlantLink::~PlantLink() { close(2.0); }

void PlantLink::write_line(const std::string& line, double timeout_s) {
  if (!up_) throw PlantError("link is down");
  const std::string data = line + "\n";
  const auto deadline = deadline_after(timeout_s);
  size_t done = 0;
  while (done < data.size()) {
    const ssize_t r = socket_ ? ::send(write_fd_, data.data() + done, data.size() - done, MSG_NOSIGNAL)
                              : write_no_sigpipe(write_fd_, data.data() + done, data.size() - done);
    if (r >= 0) {
      done += size_t(r);
      continue;
    }
    if (errno == EINTR) continue;
    if (errno != EAGAIN && errno != EWOULDBLOCK) {
      up_ = false;
      throw PlantError("write failed: " + errno_text(errno) + " (the plant hung up)");
    }
    pollfd p{write_fd_, POLLOUT, 0};
    if (::poll(&p, 1, ms_left(deadline)) == 0) {
      // Part of a line may be in the pipe: nothing more can be framed on it, not even a stop.
      if (done > 0) up_ = false;
      throw PlantError("write blocked for " + seconds_text(timeout_s) + " (the plant does not read)");
    }
  }
}

std::string PlantLink::read_line(double timeout_s) {
  const auto deadline = deadline_after(timeout_s);
  while (true) {
    const size_t nl = buffer_.find('\n');
    if (nl != std::string::npos) {
      std::string line = buffer_.substr(0, nl);
      buffer_.erase(0, nl + 1);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      return line;
    }
    if (buffer_.size() > kMaxLine) throw PlantError("reply line longer than 1 MiB");
    if (read_fd_ < 0) throw PlantError("link is closed");
    pollfd p{read_fd_, POLLIN, 0};
    const int n = ::poll(&p, 1, ms_left(deadline));
    if (n < 0 && errno == EINTR) continue;
    if (n == 0) throw PlantError("no reply within " + seconds_text(timeout_s));
    char chunk[4096];
    const ssize_t r = ::read(read_fd_, chunk, sizeof chunk);
    if (r > 0) {
      buffer_.append(chunk, size_t(r));
    } else if (r == 0) {
      up_ = false;
      throw PlantError("end of file: the plant closed the link" +
                       std::string(buffer_.empty() ? "" : " in the middle of a line"));
    } else if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
      up_ = false;
      throw PlantError("read failed: " + errno_text(errno));
    }
  }
}

std::string PlantLink::exit_status(double wait_s) {
  if (pid_ < 0 && !reaped_) return "";
  const auto deadline = deadline_after(wait_s);
  while (!reaped_) {
    const pid_t r = waitpid(pid_, &wait_status_, WNOHANG);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return "not waitable (" + errno_text(errno) + ")";
    if (r == pid_) {
      reaped_ = true;
      break;
    }
    if (Clock::now() >= deadline) return "";
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (WIFEXITED(wait_status_)) return "exited with code " + std::to_string(WEXITSTATUS(wait_status_));
  if (WIFSIGNALED(wait_status_)) return "killed by signal " + std::to_string(WTERMSIG(wait_status_));
  return "ended";
}

void PlantLink::close(double grace_s) {
  if (read_fd_ >= 0) ::close(read_fd_);
  if (write_fd_ >= 0 && write_fd_ != read_fd_) ::close(write_fd_);
  read_fd_ = write_fd_ = -1;
  up_ = false;
  if (pid_ < 0 || reaped_) return;
  if (exit_status(grace_s).empty()) {
    ::kill(pid_, SIGTERM);
    if (exit_status(1.0).empty()) {
      ::kill(pid_, SIGKILL);
      exit_status(10.0);
    }
  }
}

}  // namespace sapps
