#pragma once
// The docs/*.md files that are generated from a config registry must equal what the code generates
// now. With SAPPS_REGENERATE_DOCS=1 the file is rewritten instead (and the test skipped).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace sapps::test {

// doc: the path under docs/ ("docs/config.md"); how: the command that regenerates it, for the message.
inline void expect_generated_doc(const std::string& doc, const std::string& generated, const std::string& how) {
  const std::string path = std::filesystem::path(SAPPS_CONFIG_DIR).parent_path().string() + "/" + doc;
  const char* regenerate = std::getenv("SAPPS_REGENERATE_DOCS");
  if (regenerate && std::string(regenerate) == "1") {
    std::ofstream(path) << generated;
    GTEST_SKIP() << "rewrote " << path;
  }
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_TRUE(text.str() == generated) << path << " differs from the generated reference; regenerate it with\n  "
                                       << how;
}

}  // namespace sapps::test
