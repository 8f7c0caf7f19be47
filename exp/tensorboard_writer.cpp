#include "exp/tensorboard_writer.hpp"

#include <cstring>

#include "core/crc32c.hpp"
#include "core/error.hpp"

namespace sapps {

namespace {

void varint(std::string& s, uint64_t v) {
  while (v >= 0x80) {
    s.push_back(char(uint8_t(v) | 0x80));
    v >>= 7;
  }
  s.push_back(char(uint8_t(v)));
}

void key(std::string& s, int field, int wire_type) { varint(s, uint64_t(field) << 3 | uint64_t(wire_type)); }

template <typename T>
void fixed(std::string& s, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));  // little-endian, as protobuf's fixed types
  s.append(b, sizeof(T));
}

void bytes_field(std::string& s, int field, const std::string& b) {
  key(s, field, 2);
  varint(s, b.size());
  s += b;
}

}  // namespace

std::string TensorBoardWriter::event(double wall_time, int64_t step, const std::string& file_version,
                                     const std::vector<std::pair<std::string, double>>& values) {
  std::string e;
  key(e, 1, 1), fixed(e, wall_time);
  if (step != 0) key(e, 2, 0), varint(e, uint64_t(step));
  if (!file_version.empty()) bytes_field(e, 3, file_version);
  if (!values.empty()) {
    std::string summary;
    for (const auto& [tag, value] : values) {
      std::string v;
      bytes_field(v, 1, tag);
      key(v, 2, 5), fixed(v, float(value));
      bytes_field(summary, 1, v);
    }
    bytes_field(e, 5, summary);
  }
  return e;
}

std::string TensorBoardWriter::record(const std::string& data) {
  std::string r;
  const uint64_t n = data.size();
  fixed(r, n);
  fixed(r, masked_crc32c(crc32c(&n, 8)));
  r += data;
  fixed(r, masked_crc32c(crc32c(data.data(), data.size())));
  return r;
}

TensorBoardWriter::TensorBoardWriter(const std::string& path, double wall_time)
    : out_(path, std::ios::binary | std::ios::trunc) {
  if (!out_) throw FileError(path + ": cannot write the TensorBoard event file");
  out_ << record(event(wall_time, 0, "brain.Event:2", {})) << std::flush;
}

void TensorBoardWriter::scalars(int64_t step, double wall_time, const std::vector<std::pair<std::string, double>>& values) {
  out_ << record(event(wall_time, step, "", values)) << std::flush;
}

}  // namespace sapps
