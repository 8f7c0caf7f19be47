#pragma once
// Fake run folders for the report tests: a config.toml as run_training writes it (a preset through
// train_config_to_toml) and a hand-written result.json, so that no training is needed.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "exp/train_config_io.hpp"

namespace sapps::test {

// A fresh empty folder under the test temp dir, named after the running test.
inline std::string fresh_dir(const std::string& tag) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string dir = ::testing::TempDir() + "/report_" + info->test_suite_name() + "_" + info->name() + "_" +
                          tag + "_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline void write_text(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path) << text;
}

inline void write_config(const std::string& run_dir, const std::string& preset,
                         const std::vector<std::string>& overrides = {}) {
  write_text(run_dir + "/config.toml",
             train_config_to_toml(load_train_config(preset, overrides, SAPPS_CONFIG_DIR)));
}

struct FakeResult {
  double coupling, fluctuation, ret, sm;
  long long steps;
  double wall_s;
  unsigned seed;
  double update_fluctuation = std::numeric_limits<double>::quiet_NaN();  // written when finite
};

inline void write_result(const std::string& run_dir, const FakeResult& r) {
  nlohmann::json j = {{"test_coupling_mean", r.coupling}, {"test_action_fluctuation", r.fluctuation},
                            {"test_return", r.ret},             {"test_sm", r.sm},
                            {"steps", r.steps},                 {"epochs", 1},
                            {"wall_s", r.wall_s},               {"steps_per_s", 1000.0},
                            {"seed", r.seed},                   {"resumed_from_epoch", -1}};
  if (std::isfinite(r.update_fluctuation)) j["update_action_fluctuation"] = r.update_fluctuation;
  write_text(run_dir + "/result.json", j.dump() + "\n");
}

inline void write_run(const std::string& run_dir, const std::string& preset, const FakeResult& r) {
  write_config(run_dir, preset);
  write_result(run_dir, r);
}

// The standard tree of the tests (the numbers are dyadic so that means and stds are exact):
//   runs/v50/sapps/seed{1,2,3}   coupling 0.5 0.625 0.75, fluctuation 1 2 3, return 10 12 14, Sm 0.25,
//                                steps 3200 3200 1600, wall 1 2 3, sampled update fluctuation 2.5 2.75 3
//   runs/v50/sapps/seed4         config.toml only: unfinished
//   runs/v50/ppo/seed{1,2}       coupling 0.25 0.75, fluctuation 4 6, return 1 3, Sm 0.5 1, steps 3200
//   runs/deeper/v500/caps/seed7  coupling 0.4, one seed
inline void write_standard_tree(const std::string& root) {
  const std::string s = root + "/runs/v50/sapps/";
  write_run(s + "seed1", "ao/v50/sapps", {0.5, 1, 10, 0.25, 3200, 1, 1, 2.5});
  write_run(s + "seed2", "ao/v50/sapps", {0.625, 2, 12, 0.25, 3200, 2, 2, 2.75});
  write_run(s + "seed3", "ao/v50/sapps", {0.75, 3, 14, 0.25, 1600, 3, 3, 3.0});
  write_config(s + "seed4", "ao/v50/sapps");
  write_run(root + "/runs/v50/ppo/seed1", "ao/v50/ppo", {0.25, 4, 1, 0.5, 3200, 10, 1});
  write_run(root + "/runs/v50/ppo/seed2", "ao/v50/ppo", {0.75, 6, 3, 1, 3200, 20, 2});
  write_run(root + "/runs/deeper/v500/caps/seed7", "ao/v500/caps", {0.4, 0.5, 5, 0.125, 3200, 5, 7});
}

}  // namespace sapps::test
