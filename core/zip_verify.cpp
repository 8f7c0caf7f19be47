#include "core/zip_verify.hpp"

#include <zlib.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.hpp"

namespace sapps {

namespace {

constexpr uint32_t kLocalHeader = 0x04034b50, kCentralHeader = 0x02014b50, kEndOfCentral = 0x06054b50,
                   kZip64End = 0x06064b50, kZip64Locator = 0x07064b50;

// Little-endian reads, bounds-checked against the whole archive.
class Reader {
 public:
  Reader(std::string_view bytes, const std::string& what) : b_(bytes), what_(what) {}
  uint64_t size() const { return b_.size(); }
  void need(uint64_t at, uint64_t n, const std::string& field) const {
    if (at > b_.size() || n > b_.size() - at) fail(at, field + " runs past the end of the file (" + std::to_string(b_.size()) + " bytes)");
  }
  uint64_t le(uint64_t at, int n, const std::string& field) const {
    need(at, uint64_t(n), field);
    uint64_t v = 0;
    for (int i = n - 1; i >= 0; --i) v = (v << 8) | uint8_t(b_[at + uint64_t(i)]);
    return v;
  }
  std::string_view slice(uint64_t at, uint64_t n, const std::string& field) const {
    need(at, n, field);
    return b_.substr(at, n);
  }
  [[noreturn]] void fail(uint64_t at, const std::string& why) const {
    throw FileError(what_ + ": not a valid checkpoint archive: " + why + " (byte " + std::to_string(at) + ")");
  }

 private:
  std::string_view b_;
  const std::string& what_;
};

// A ZIP64 extended-information field overrides the 32-bit values that are all ones, in this order.
void apply_zip64_extra(const Reader& r, uint64_t extra_at, uint64_t extra_len, uint64_t& size, uint64_t& csize,
                       uint64_t& offset) {
  for (uint64_t p = extra_at; p + 4 <= extra_at + extra_len;) {
    const uint64_t id = r.le(p, 2, "extra field id"), len = r.le(p + 2, 2, "extra field length");
    if (p + 4 + len > extra_at + extra_len) r.fail(p, "an extra field runs past its header");
    if (id == 0x0001) {
      uint64_t q = p + 4;
      auto take = [&](uint64_t& v) {
        if (v != 0xFFFFFFFFu) return;
        if (q + 8 > p + 4 + len) r.fail(q, "ZIP64 extra field too short");
        v = r.le(q, 8, "ZIP64 value"), q += 8;
      };
      take(size), take(csize), take(offset);
    }
    p += 4 + len;
  }
}

// CRC-32 and length of a raw-deflate stream's output (LibTorch deflates the archive's code/ texts).
bool inflated_crc(std::string_view in, uint64_t& size, uint32_t& crc) {
  z_stream z{};
  if (inflateInit2(&z, -MAX_WBITS) != Z_OK) return false;
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
  z.avail_in = uInt(in.size());
  std::vector<Bytef> out(1 << 16);
  size = 0, crc = 0;
  int rc = Z_OK;
  while (rc == Z_OK) {
    z.next_out = out.data();
    z.avail_out = uInt(out.size());
    rc = inflate(&z, Z_NO_FLUSH);
    const size_t produced = out.size() - z.avail_out;
    crc = uint32_t(::crc32(crc, out.data(), uInt(produced)));
    size += produced;
    if (rc == Z_BUF_ERROR && z.avail_in == 0) break;  // the input ended before the stream did
  }
  inflateEnd(&z);
  return rc == Z_STREAM_END;
}

}  // namespace

uint32_t crc32_ieee(const void* data, size_t n, uint32_t crc) {
  const auto* p = static_cast<const Bytef*>(data);
  for (; n > 0;) {  // zlib takes the length as a 32-bit uInt
    const auto chunk = uInt(std::min<size_t>(n, 1u << 30));
    crc = uint32_t(::crc32(crc, p, chunk));
    p += chunk, n -= chunk;
  }
  return crc;
}

std::vector<ZipEntry> verify_zip(std::string_view bytes, const std::string& what) {
  const Reader r(bytes, what);
  if (r.size() < 22) r.fail(0, "shorter than an end-of-central-directory record");
  // The end record is the last 22 bytes plus a comment of at most 65535 bytes.
  uint64_t eocd = r.size() - 22;
  const uint64_t lowest = r.size() > 22 + 65535 ? r.size() - 22 - 65535 : 0;
  while (true) {
    if (r.le(eocd, 4, "signature") == kEndOfCentral && eocd + 22 + r.le(eocd + 20, 2, "comment length") == r.size()) break;
    if (eocd == lowest) r.fail(r.size(), "no end-of-central-directory record at the end of the file (truncated?)");
    --eocd;
  }
  uint64_t entries = r.le(eocd + 10, 2, "entry count");
  uint64_t cd_size = r.le(eocd + 12, 4, "central directory size");
  uint64_t cd_offset = r.le(eocd + 16, 4, "central directory offset");
  if (r.le(eocd + 4, 2, "disk number") != 0 || r.le(eocd + 6, 2, "central directory disk") != 0 ||
      r.le(eocd + 8, 2, "entries on this disk") != entries)
    r.fail(eocd, "a multi-disk archive");
  // A ZIP64 locator right before the end record is what readers (LibTorch's miniz) follow, whether
  // or not the 32-bit fields overflowed: check it and take its values.
  const bool zip64 = eocd >= 20 && r.le(eocd - 20, 4, "ZIP64 locator") == kZip64Locator;
  if (!zip64 && (entries == 0xFFFF || cd_size == 0xFFFFFFFFu || cd_offset == 0xFFFFFFFFu))
    r.fail(eocd, "ZIP64 values without a ZIP64 locator");
  if (zip64) {
    const uint64_t z = r.le(eocd - 20 + 8, 8, "ZIP64 end record offset");
    if (z + 56 > eocd - 20 || r.le(z, 4, "ZIP64 end record") != kZip64End)
      r.fail(eocd - 20 + 8, "no ZIP64 end record where the locator points");
    const uint64_t entries64 = r.le(z + 32, 8, "ZIP64 entry count"), cd_size64 = r.le(z + 40, 8, "ZIP64 central directory size"),
                   cd_offset64 = r.le(z + 48, 8, "ZIP64 central directory offset");
    if ((entries != 0xFFFF && entries != entries64) || (cd_size != 0xFFFFFFFFu && cd_size != cd_size64) ||
        (cd_offset != 0xFFFFFFFFu && cd_offset != cd_offset64) || r.le(z + 24, 8, "ZIP64 entries on this disk") != entries64)
      r.fail(z, "the ZIP64 end record and the end record disagree");
    if (cd_offset64 + cd_size64 != z) r.fail(z, "the central directory does not end where the ZIP64 end record starts");
    entries = entries64, cd_size = cd_size64, cd_offset = cd_offset64;
  } else if (cd_offset + cd_size != eocd) {
    r.fail(eocd, "the central directory does not end where the end record starts");
  }
  r.need(cd_offset, cd_size, "the central directory");
  if (entries == 0) r.fail(eocd, "no entries");

  std::vector<ZipEntry> out;
  uint64_t p = cd_offset;
  for (uint64_t i = 0; i < entries; ++i) {
    if (p + 46 > cd_offset + cd_size || r.le(p, 4, "central header") != kCentralHeader)
      r.fail(p, "central directory entry " + std::to_string(i) + " is missing or has a bad signature");
    const uint64_t method = r.le(p + 10, 2, "method");
    const auto crc = uint32_t(r.le(p + 16, 4, "crc"));
    uint64_t csize = r.le(p + 20, 4, "compressed size"), size = r.le(p + 24, 4, "size");
    const uint64_t name_len = r.le(p + 28, 2, "name length"), extra_len = r.le(p + 30, 2, "extra length"),
                   comment_len = r.le(p + 32, 2, "comment length");
    uint64_t local = r.le(p + 42, 4, "local header offset");
    ZipEntry e;
    e.name = std::string(r.slice(p + 46, name_len, "entry name"));
    apply_zip64_extra(r, p + 46 + name_len, extra_len, size, csize, local);
    const std::string entry = "entry '" + e.name + "'";
    if (method != 0 && method != 8)
      r.fail(p + 10, entry + " uses compression method " + std::to_string(method) + " (LibTorch writes stored or deflated entries)");
    if (method == 0 && csize != size) r.fail(p + 20, entry + ": stored with different compressed and uncompressed sizes");
    // The local header must name the same entry; its data follows its own name and extra field.
    if (r.le(local, 4, entry + " local header") != kLocalHeader) r.fail(local, entry + ": no local header where the directory points");
    const uint64_t lname = r.le(local + 26, 2, "local name length"), lextra = r.le(local + 28, 2, "local extra length");
    if (r.slice(local + 30, lname, "local name") != e.name) r.fail(local + 30, entry + ": the local header names another entry");
    if (r.le(local + 8, 2, "local method") != method) r.fail(local + 8, entry + ": local and central methods differ");
    e.offset = local + 30 + lname + lextra;
    e.size = size;
    e.crc32 = crc;
    const std::string_view data = r.slice(e.offset, csize, entry + " data");
    uint64_t actual_size = data.size();
    uint32_t actual = 0;
    if (method == 0) {
      actual = crc32_ieee(data.data(), data.size());
    } else if (!inflated_crc(data, actual_size, actual)) {
      r.fail(e.offset, entry + ": its deflated data is corrupted");
    }
    if (actual_size != size)
      r.fail(e.offset, entry + ": " + std::to_string(actual_size) + " bytes of data where the directory records " + std::to_string(size));
#ifndef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION  // the fuzzer's mutations must get past it
    if (actual != crc) {
      std::ostringstream m;
      m << entry << ": CRC-32 mismatch (recorded " << std::hex << crc << ", data " << actual << "): the file is corrupted";
      r.fail(e.offset, m.str());
    }
#endif
    out.push_back(std::move(e));
    p += 46 + name_len + extra_len + comment_len;
  }
  return out;
}

void verify_zip_file(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw FileError(path + ": no such file");
  if (!std::filesystem::is_regular_file(path, ec)) throw FileError(path + ": not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path + ": cannot open for reading");
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw FileError(path + ": read error");
  verify_zip(s.view(), path);
}

}  // namespace sapps
