// The teacher dataset file (rl/teacher_dataset.hpp): what is written reads back the same, and every
// kind of bad file is refused with the byte where its defect is.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>

#include "core/crc32c.hpp"
#include "rl/teacher_dataset.hpp"

using namespace sapps;

namespace {

// Three rows of a stack-2 layout: 2 × (3 observations + 2 actions) = 10 state values, 2 labels.
TeacherDataset small_dataset() {
  TeacherDataset d;
  d.teacher = "shack-hartmann";  // 14 bytes: the name is padded to 16
  d.state_dim = 10, d.action_dim = 2, d.stack = 2, d.obs_dim = 3;
  for (int r = 0; r < 3; ++r) {
    for (int j = 0; j < 10; ++j) d.states.push_back(float(r * 100 + j) * 0.25f);
    for (int j = 0; j < 2; ++j) d.labels.push_back(-float(r) - 0.5f * float(j));
  }
  return d;
}

void put_u32(std::string& b, size_t at, uint32_t v) { std::memcpy(&b[at], &v, 4); }
void put_u64(std::string& b, size_t at, uint64_t v) { std::memcpy(&b[at], &v, 8); }
void restamp(std::string& b) { put_u32(b, b.size() - 4, crc32c(b.data(), b.size() - 4)); }

// The offset the decoder names for `bytes`, or -1 if it accepts them.
int64_t refused_at(const std::string& bytes, std::string* message = nullptr) {
  try {
    decode_teacher_dataset(bytes, "d.sds");
  } catch (const MalformedFileError& e) {
    if (message) *message = e.what();
    return int64_t(e.offset());
  }
  return -1;
}

}  // namespace

TEST(TeacherDataset, WhatIsWrittenReadsBackTheSame) {
  const TeacherDataset d = small_dataset();
  const std::string bytes = encode_teacher_dataset(d);
  EXPECT_EQ(bytes.size(), 64u + 16u + 3u * 12u * 4u + 4u);
  EXPECT_EQ(bytes.substr(0, 8), "SAPPSTDS");
  const TeacherDataset back = decode_teacher_dataset(bytes, "d.sds");
  EXPECT_EQ(back.teacher, d.teacher);
  EXPECT_EQ(back.state_dim, 10);
  EXPECT_EQ(back.action_dim, 2);
  EXPECT_EQ(back.stack, 2);
  EXPECT_EQ(back.obs_dim, 3);
  EXPECT_EQ(back.rows(), 3);
  EXPECT_EQ(back.states, d.states);
  EXPECT_EQ(back.labels, d.labels);
  // Rows are interleaved, state then label: row 1's first label sits after row 0 and row 1's state.
  float v;
  std::memcpy(&v, bytes.data() + 80 + (12 + 10) * 4, 4);
  EXPECT_EQ(v, d.labels[2]);
  // Through a file, atomically written.
  const std::string path = (std::filesystem::temp_directory_path() / "sapps_teacher_dataset_roundtrip.sds").string();
  write_teacher_dataset(path, d);
  EXPECT_EQ(read_teacher_dataset(path).states, d.states);
  std::filesystem::remove(path);
  // An empty dataset is a valid file too (a header, no rows).
  TeacherDataset none = d;
  none.states.clear(), none.labels.clear();
  EXPECT_EQ(decode_teacher_dataset(encode_teacher_dataset(none), "e.sds").rows(), 0);
}

TEST(TeacherDataset, EveryBadFileIsRefusedAtTheByteOfItsDefect) {
  const std::string good = encode_teacher_dataset(small_dataset());
  ASSERT_EQ(refused_at(good), -1);
  const size_t data = 80, row = 48;  // where the rows start; bytes per row
  struct Case {
    const char* what;
    std::function<void(std::string&)> damage;
    int64_t offset;
  };
  const std::vector<Case> cases = {
      {"no header", [](std::string& b) { b.resize(20); }, 20},
      {"wrong magic", [](std::string& b) { b[5] = 'X'; }, 0},
      {"unknown version", [](std::string& b) { put_u32(b, 8, 7), restamp(b); }, 8},
      {"header size", [](std::string& b) { put_u32(b, 12, 60), restamp(b); }, 12},
      {"cut short", [](std::string& b) { b.resize(b.size() - 10); }, int64_t(good.size() - 10)},
      {"bytes after the end", [](std::string& b) { b += "junk"; }, int64_t(good.size())},
      {"flipped data bit", [&](std::string& b) { b[data + 5] ^= 0x10; }, int64_t(good.size() - 4)},
      {"zero state_dim", [](std::string& b) { put_u32(b, 32, 0), restamp(b); }, 32},
      {"zero action_dim", [](std::string& b) { put_u32(b, 36, 0), restamp(b); }, 36},
      {"stack too deep", [](std::string& b) { put_u32(b, 40, 5000), restamp(b); }, 40},
      {"zero obs_dim", [](std::string& b) { put_u32(b, 44, 0), restamp(b); }, 44},
      {"layout disagrees with state_dim", [](std::string& b) { put_u32(b, 44, 4), restamp(b); }, 32},
      {"teacher name past the end", [](std::string& b) { put_u32(b, 48, 4000), restamp(b); }, 48},
      {"reserved byte set", [](std::string& b) { b[57] = 1, restamp(b); }, 57},
      {"name padding set", [](std::string& b) { b[64 + 15] = 'x', restamp(b); }, 64 + 15},
      {"more rows than data", [](std::string& b) { put_u64(b, 24, 4), restamp(b); }, 24},
      {"huge row count", [](std::string& b) { put_u64(b, 24, ~uint64_t(0) / 8), restamp(b); }, 24},
      {"NaN in row 1's state", [&](std::string& b) {
         const float nan = std::numeric_limits<float>::quiet_NaN();
         std::memcpy(&b[data + row + 3 * 4], &nan, 4), restamp(b);
       }, int64_t(data + row + 3 * 4)},
      {"infinity in row 2's second label", [&](std::string& b) {
         const float inf = std::numeric_limits<float>::infinity();
         std::memcpy(&b[data + 2 * row + (10 + 1) * 4], &inf, 4), restamp(b);
       }, int64_t(data + 2 * row + (10 + 1) * 4)},
  };
  for (const Case& c : cases) {
    std::string b = good;
    c.damage(b);
    std::string message;
    EXPECT_EQ(refused_at(b, &message), c.offset) << c.what << ": " << message;
    EXPECT_NE(message.find("d.sds: byte " + std::to_string(c.offset) + ": "), std::string::npos) << c.what << ": " << message;
  }
  // A missing file, and a folder, are named as such.
  EXPECT_THROW(read_teacher_dataset("/nonexistent/teacher.sds"), FileError);
  EXPECT_THROW(read_teacher_dataset(std::filesystem::temp_directory_path().string()), FileError);
}

TEST(TeacherDataset, AnInconsistentDatasetIsNotWritten) {
  TeacherDataset d = small_dataset();
  d.obs_dim = 4;  // 2 × (4 + 2) = 12, not 10
  EXPECT_THROW(encode_teacher_dataset(d), InputError);
  d = small_dataset();
  d.states.pop_back();
  EXPECT_THROW(encode_teacher_dataset(d), InputError);
}
