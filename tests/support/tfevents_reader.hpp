#pragma once
// An independent reader of TensorBoard event files for the tests: checks both CRCs of every record
// and decodes the protobuf fields sapps writes (Event.wall_time/step/file_version/summary,
// Summary.value, Value.tag/simple_value), skipping any other field by its wire type.
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/crc32c.hpp"

namespace sapps::test {

struct TfEvent {
  double wall_time = 0;
  int64_t step = 0;
  std::string file_version;
  std::map<std::string, float> scalars;
};

struct ProtoReader {
  const std::string& s;
  size_t at = 0, end;
  uint64_t varint() {
    uint64_t v = 0;
    for (int shift = 0;; shift += 7) {
      if (at >= end || shift > 63) throw std::runtime_error("bad varint");
      const uint8_t b = uint8_t(s[at++]);
      v |= uint64_t(b & 0x7F) << shift;
      if (!(b & 0x80)) return v;
    }
  }
  template <typename T>
  T fixed() {
    if (at + sizeof(T) > end) throw std::runtime_error("truncated fixed field");
    T v;
    std::memcpy(&v, s.data() + at, sizeof(T));
    at += sizeof(T);
    return v;
  }
  std::string bytes() {
    const uint64_t n = varint();
    if (at + n > end) throw std::runtime_error("truncated bytes field");
    std::string b = s.substr(at, n);
    at += n;
    return b;
  }
  void skip(int wire) {
    if (wire == 0) varint();
    else if (wire == 1) fixed<uint64_t>();
    else if (wire == 2) bytes();
    else if (wire == 5) fixed<uint32_t>();
    else throw std::runtime_error("unknown wire type");
  }
};

inline TfEvent decode_event(const std::string& data) {
  TfEvent e;
  ProtoReader r{data, 0, data.size()};
  while (r.at < r.end) {
    const uint64_t k = r.varint();
    const int field = int(k >> 3), wire = int(k & 7);
    if (field == 1 && wire == 1) e.wall_time = r.fixed<double>();
    else if (field == 2 && wire == 0) e.step = int64_t(r.varint());
    else if (field == 3 && wire == 2) e.file_version = r.bytes();
    else if (field == 5 && wire == 2) {
      const std::string summary = r.bytes();
      ProtoReader sr{summary, 0, summary.size()};
      while (sr.at < sr.end) {
        const uint64_t sk = sr.varint();
        if ((sk >> 3) != 1 || (sk & 7) != 2) { sr.skip(int(sk & 7)); continue; }
        const std::string value = sr.bytes();
        ProtoReader vr{value, 0, value.size()};
        std::string tag;
        float v = 0;
        while (vr.at < vr.end) {
          const uint64_t vk = vr.varint();
          if ((vk >> 3) == 1 && (vk & 7) == 2) tag = vr.bytes();
          else if ((vk >> 3) == 2 && (vk & 7) == 5) v = vr.fixed<float>();
          else vr.skip(int(vk & 7));
        }
        e.scalars[tag] = v;
      }
    } else {
      r.skip(wire);
    }
  }
  return e;
}

// Every record of the file; throws on a bad length CRC, data CRC or a truncated record.
inline std::vector<TfEvent> read_tfevents(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const std::string f((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<TfEvent> out;
  size_t at = 0;
  while (at < f.size()) {
    if (at + 12 > f.size()) throw std::runtime_error("truncated record header");
    uint64_t n;
    uint32_t len_crc, data_crc;
    std::memcpy(&n, f.data() + at, 8);
    std::memcpy(&len_crc, f.data() + at + 8, 4);
    if (masked_crc32c(crc32c(f.data() + at, 8)) != len_crc) throw std::runtime_error("length CRC");
    if (at + 12 + n + 4 > f.size()) throw std::runtime_error("truncated record");
    const std::string data = f.substr(at + 12, n);
    std::memcpy(&data_crc, f.data() + at + 12 + n, 4);
    if (masked_crc32c(crc32c(data.data(), data.size())) != data_crc) throw std::runtime_error("data CRC");
    out.push_back(decode_event(data));
    at += 12 + n + 4;
  }
  return out;
}

}  // namespace sapps::test
