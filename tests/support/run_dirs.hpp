#pragma once
// Run folders for the tests that drive the binary: a fresh temporary folder, and a run's per-epoch
// records (metrics.jsonl), optionally without the fields that depend on timing.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace sapps::test {

// TempDir()/sapps_<name>, removed first.
inline std::string fresh_dir(const std::string& name) {
  const std::string d = testing::TempDir() + "/sapps_" + name;
  std::filesystem::remove_all(d);
  return d;
}

// metrics.jsonl of a run folder, one JSON object per line; a half-written last line is skipped.
inline std::vector<nlohmann::json> read_records(const std::string& dir, bool without_timing) {
  std::ifstream in(dir + "/metrics.jsonl");
  std::vector<nlohmann::json> out;
  std::string line;
  while (std::getline(in, line)) {
    auto j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded()) continue;
    if (without_timing) j.erase("wall_s"), j.erase("steps_per_s");
    out.push_back(j);
  }
  return out;
}

}  // namespace sapps::test
