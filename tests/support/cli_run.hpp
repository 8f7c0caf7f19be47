#pragma once
// Runs the `sapps` binary (SAPPS_BINARY) with arguments and parses the JSON object of its last line.
#include <sys/wait.h>

#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

namespace sapps::test {

struct CliRun {
  int code;
  std::string out;  // stdout and stderr
  nlohmann::json last;
};

inline CliRun run_cli(const std::string& args) {
  const std::string cmd = std::string(SAPPS_BINARY) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  CliRun r;
  char buf[4096];
  while (fgets(buf, sizeof buf, p)) r.out += buf;
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  const size_t end = r.out.find_last_not_of('\n');
  const size_t start = end == std::string::npos ? std::string::npos : r.out.rfind('\n', end);
  const size_t from = start == std::string::npos ? 0 : start + 1;
  r.last = end == std::string::npos ? nlohmann::json() : nlohmann::json::parse(r.out.substr(from, end - from + 1), nullptr, false);
  return r;
}

}  // namespace sapps::test
