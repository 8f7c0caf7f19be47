#include "rl/teacher_dataset.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>

#include "core/atomic_file.hpp"
#include "core/crc32c.hpp"
#include "core/file_probe.hpp"

namespace sapps {

namespace {

constexpr char kMagic[8] = {'S', 'A', 'P', 'P', 'S', 'T', 'D', 'S'};
constexpr uint32_t kVersion = 1;
constexpr uint32_t kHeaderBytes = 64;
constexpr uint32_t kMaxDim = 1 << 20;       // any one width
constexpr uint32_t kMaxTeacherName = 4096;  // bytes

void put_u32(std::string& b, size_t at, uint32_t v) { std::memcpy(&b[at], &v, 4); }
void put_u64(std::string& b, size_t at, uint64_t v) { std::memcpy(&b[at], &v, 8); }
uint32_t get_u32(const std::string& b, size_t at) {
  uint32_t v;
  std::memcpy(&v, b.data() + at, 4);
  return v;
}
uint64_t get_u64(const std::string& b, size_t at) {
  uint64_t v;
  std::memcpy(&v, b.data() + at, 8);
  return v;
}
size_t padded4(size_t n) { return (n + 3) / 4 * 4; }

// Empty when state_dim is what the layout says; otherwise why not.
std::string layout_defect(int64_t state_dim, int64_t action_dim, int64_t stack, int64_t obs_dim) {
  const int64_t want = stack > 0 ? stack * (obs_dim + action_dim) : obs_dim;
  if (want == state_dim) return "";
  return "state_dim " + std::to_string(state_dim) + " is not the layout's " + std::to_string(want) + " (stack " +
         std::to_string(stack) + " × (obs_dim " + std::to_string(obs_dim) + " + action_dim " + std::to_string(action_dim) +
         "); stack 0: obs_dim)";
}

}  // namespace

std::string encode_teacher_dataset(const TeacherDataset& d) {
  if (d.state_dim <= 0 || d.action_dim <= 0) throw InputError("teacher dataset: state_dim and action_dim must be > 0");
  if (d.states.size() != size_t(d.rows()) * size_t(d.state_dim) || d.labels.size() % size_t(d.action_dim) != 0)
    throw InputError("teacher dataset: states and labels hold different numbers of rows");
  if (const std::string why = layout_defect(d.state_dim, d.action_dim, d.stack, d.obs_dim); !why.empty())
    throw InputError("teacher dataset: " + why);
  const size_t name = padded4(d.teacher.size());
  const size_t total = kHeaderBytes + name + (d.states.size() + d.labels.size()) * 4 + 4;
  std::string b(total, '\0');
  std::memcpy(&b[0], kMagic, 8);
  put_u32(b, 8, kVersion);
  put_u32(b, 12, kHeaderBytes);
  put_u64(b, 16, total);
  put_u64(b, 24, uint64_t(d.rows()));
  put_u32(b, 32, uint32_t(d.state_dim));
  put_u32(b, 36, uint32_t(d.action_dim));
  put_u32(b, 40, uint32_t(d.stack));
  put_u32(b, 44, uint32_t(d.obs_dim));
  put_u32(b, 48, uint32_t(d.teacher.size()));
  std::memcpy(&b[kHeaderBytes], d.teacher.data(), d.teacher.size());
  char* row = &b[kHeaderBytes + name];
  for (int64_t r = 0; r < d.rows(); ++r) {
    std::memcpy(row, d.states.data() + r * d.state_dim, size_t(d.state_dim) * 4);
    row += size_t(d.state_dim) * 4;
    std::memcpy(row, d.labels.data() + r * d.action_dim, size_t(d.action_dim) * 4);
    row += size_t(d.action_dim) * 4;
  }
  put_u32(b, total - 4, crc32c(b.data(), total - 4));
  return b;
}

TeacherDataset decode_teacher_dataset(const std::string& b, const std::string& path) {
  const size_t size = b.size();
  if (size < kHeaderBytes + 4)
    throw MalformedFileError(path, size, "truncated: " + std::to_string(size) + " bytes, not even a header (68)");
  if (std::memcmp(b.data(), kMagic, 8) != 0) throw MalformedFileError(path, 0, "not a sapps teacher dataset (no SAPPSTDS magic)");
  const uint32_t version = get_u32(b, 8);
  if (version != kVersion)
    throw MalformedFileError(path, 8, "format version " + std::to_string(version) + "; this sapps reads version 1");
  if (get_u32(b, 12) != kHeaderBytes) throw MalformedFileError(path, 12, "header size is not 64 bytes");
  const uint64_t file_bytes = get_u64(b, 16);
  if (file_bytes > size)
    throw MalformedFileError(path, size, "truncated: " + std::to_string(size) + " of the header's " + std::to_string(file_bytes) + " bytes");
  if (file_bytes < size)
    throw MalformedFileError(path, file_bytes, std::to_string(size - file_bytes) + " bytes after the end the header states");
  const uint32_t stored = get_u32(b, size - 4);
  const bool crc_ok = crc32c(b.data(), size - 4) == stored;
#ifndef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION  // the fuzzer's mutations must get past it
  if (!crc_ok)
    throw MalformedFileError(path, size - 4, "checksum mismatch (CRC-32C of bytes 0.." + std::to_string(size - 5) + "): the file is corrupt");
#else
  (void)crc_ok;
#endif

  TeacherDataset d;
  const uint64_t rows = get_u64(b, 24);
  const uint32_t sd = get_u32(b, 32), ad = get_u32(b, 36), stack = get_u32(b, 40), od = get_u32(b, 44);
  if (sd == 0 || sd > kMaxDim) throw MalformedFileError(path, 32, "state_dim " + std::to_string(sd) + " (1 to 2^20 allowed)");
  if (ad == 0 || ad > kMaxDim) throw MalformedFileError(path, 36, "action_dim " + std::to_string(ad) + " (1 to 2^20 allowed)");
  if (stack > 1024) throw MalformedFileError(path, 40, "stack " + std::to_string(stack) + " (0 to 1024 allowed)");
  if (od == 0 || od > kMaxDim) throw MalformedFileError(path, 44, "obs_dim " + std::to_string(od) + " (1 to 2^20 allowed)");
  if (const std::string why = layout_defect(sd, ad, stack, od); !why.empty()) throw MalformedFileError(path, 32, why);
  const uint32_t name = get_u32(b, 48);
  if (name > kMaxTeacherName) throw MalformedFileError(path, 48, "teacher name of " + std::to_string(name) + " bytes (at most 4096)");
  for (size_t at = 52; at < kHeaderBytes; ++at)
    if (b[at] != 0) throw MalformedFileError(path, at, "reserved header byte is not zero");
  const size_t data_at = kHeaderBytes + padded4(name);
  if (data_at > size - 4)
    throw MalformedFileError(path, 48, "a teacher name of " + std::to_string(name) + " bytes runs past the checksum");
  const uint64_t row_bytes = uint64_t(sd + ad) * 4;
  const uint64_t data_bytes = size - 4 - data_at;
  if (rows > data_bytes / row_bytes || rows * row_bytes != data_bytes)
    throw MalformedFileError(path, 24,
                           std::to_string(rows) + " rows of " + std::to_string(row_bytes) + " bytes do not fill the " +
                               std::to_string(data_bytes) + " data bytes between the teacher name and the checksum");
  for (size_t at = kHeaderBytes + name; at < data_at; ++at)
    if (b[at] != 0) throw MalformedFileError(path, at, "the teacher name's padding is not zero");
  d.teacher.assign(b.data() + kHeaderBytes, name);
  d.state_dim = int(sd), d.action_dim = int(ad), d.stack = int(stack), d.obs_dim = int(od);
  d.states.resize(size_t(rows) * sd);
  d.labels.resize(size_t(rows) * ad);
  const char* p = b.data() + data_at;
  for (uint64_t r = 0; r < rows; ++r) {
    std::memcpy(d.states.data() + r * sd, p, size_t(sd) * 4);
    std::memcpy(d.labels.data() + r * ad, p + size_t(sd) * 4, size_t(ad) * 4);
    p += row_bytes;
  }
  // A NaN or infinity would poison the fit: refuse it where it is.
  auto first_bad = [](const std::vector<float>& v) {
    for (size_t i = 0; i < v.size(); ++i)
      if (!std::isfinite(v[i])) return int64_t(i);
    return int64_t(-1);
  };
  for (int part = 0; part < 2; ++part) {
    const int64_t i = first_bad(part == 0 ? d.states : d.labels);
    if (i < 0) continue;
    const uint64_t width = part == 0 ? sd : ad, r = uint64_t(i) / width, col = uint64_t(i) % width;
    const uint64_t at = data_at + r * row_bytes + (part == 0 ? 0 : uint64_t(sd) * 4) + col * 4;
    throw MalformedFileError(path, at, std::string("row ") + std::to_string(r) + ", " + (part == 0 ? "state" : "label") +
                                         " value " + std::to_string(col) + " is not finite");
  }
  return d;
}

void write_teacher_dataset(const std::string& path, const TeacherDataset& d) {
  write_file_atomically(path, encode_teacher_dataset(d));
}

TeacherDataset read_teacher_dataset(const std::string& path) {
  if (!names_regular_file(path)) throw FileError(path + ": no such teacher dataset file");
  std::ifstream f(path, std::ios::binary);
  if (!f) throw FileError(path + ": cannot open the teacher dataset");
  const std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (f.bad()) throw FileError(path + ": read error");
  return decode_teacher_dataset(bytes, path);
}

}  // namespace sapps
