#pragma once
// Verifies a ZIP archive of stored or deflated entries against its own CRC-32s: the format of
// LibTorch's checkpoint files (torch::serialize::OutputArchive::save_to). LibTorch 1.13 never checks
// those CRCs when it reads, so a flipped byte in a weight would load silently; sapps checks them
// before every load (eval, --resume, --init-from, export).
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace sapps {

struct ZipEntry {
  std::string name;
  uint64_t offset = 0;  // of the entry's data in the archive
  uint64_t size = 0;    // uncompressed
  uint32_t crc32 = 0;
};

// The entries of `bytes` after every check: end-of-central-directory record (ZIP64 too) within the
// file, each central and local header well-formed and agreeing (name, method), method stored or
// deflate, data inside the file, its (inflated) length and CRC-32 equal to the recorded ones. Throws FileError naming `what`
// (usually the path), the entry and the byte offset of the first inconsistency.
std::vector<ZipEntry> verify_zip(std::string_view bytes, const std::string& what);

// Reads `path` and verifies it (FileError also for a missing file, a folder, a read error).
void verify_zip_file(const std::string& path);

// The IEEE 802.3 CRC-32 that ZIP uses (polynomial 0xEDB88320, reflected).
uint32_t crc32_ieee(const void* data, size_t n, uint32_t crc = 0);

}  // namespace sapps
