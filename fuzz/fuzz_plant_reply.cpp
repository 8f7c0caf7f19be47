// libFuzzer target: the plant protocol's reply parsing (PlantEnv's request(), parse_box,
// parse_vector, parse_info in envs/plant/plant_env.cpp), fed through a real PlantLink. The input is the
// plant's side of a session, one reply per line: hello, reset, then steps until the episode or the
// session ends. Whatever the plant says, PlantEnv either works or throws PlantError; nothing crashes
// or hangs, and another exception type is a finding too.
//
// The parsing is private to plant_env.cpp, so it is reached from outside: the replies wait in a
// loopback TCP connection (written before the handshake, then end of stream), so every read
// returns at once and one input is one deterministic session.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "envs/plant/plant_env.hpp"

namespace {

int listener = -1, port = 0;

void listen_once() {
  listener = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  if (listener < 0 || bind(listener, reinterpret_cast<sockaddr*>(&a), len) != 0 || listen(listener, 4) != 0 ||
      getsockname(listener, reinterpret_cast<sockaddr*>(&a), &len) != 0)
    std::abort();
  port = ntohs(a.sin_port);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (listener < 0) listen_once();
  const sapps::PlantTimeouts t{2, 2, 2, 2, 2};  // never waited for: the replies are already there
  int plant = -1;
  try {
    sapps::PlantLink link = sapps::PlantLink::connect("127.0.0.1", port, 2.0);
    plant = accept4(listener, nullptr, nullptr, SOCK_CLOEXEC);
    if (plant < 0) std::abort();
    // All replies at once (the input is far below the socket buffers), then end of stream.
    for (size_t done = 0; done < size;) {
      const ssize_t n = write(plant, data + done, size - done);
      if (n <= 0) std::abort();
      done += size_t(n);
    }
    shutdown(plant, SHUT_WR);
    sapps::PlantEnv env(std::move(link), t);
    std::vector<double> obs;
    sapps::Info info;
    env.reset(0, obs, info);
    // An action as the trainer sends it; a huge announced box is not stepped (the request alone
    // would outgrow the socket buffer, and nothing reads it).
    if (env.action_space().size() > 0 && env.action_space().size() <= 4096) {
      const std::vector<double> action(size_t(env.action_space().size()), 0.0);
      sapps::Transition tr;
      for (int k = 0; k < 8 && !tr.terminated && !tr.truncated; ++k) env.step(action, tr);
    }
    env.stop("fuzz");
    env.close();
  } catch (const sapps::PlantError&) {
  }
  if (plant >= 0) close(plant);
  return 0;
}
