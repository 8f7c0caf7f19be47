// Writes the checkpoint fuzzer's starting corpus: ZIP archives laid out as LibTorch writes its
// checkpoints (stored data entries, deflated code entries, ZIP64 end records), made here with zlib,
// plus the same without ZIP64 and with an archive comment.
#include <zlib.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/atomic_file.hpp"
#include "core/zip_verify.hpp"

using namespace sapps;

namespace {

void le(std::string& b, uint64_t v, int n) {
  for (int i = 0; i < n; ++i) b += char((v >> (8 * i)) & 0xFF);
}

struct Entry {
  std::string name, data;
  bool deflate = false;
};

std::string deflated(const std::string& in) {
  z_stream z{};
  deflateInit2(&z, 6, Z_DEFLATED, -MAX_WBITS, 8, Z_DEFAULT_STRATEGY);
  std::string out(deflateBound(&z, uLong(in.size())), '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
  z.avail_in = uInt(in.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = uInt(out.size());
  deflate(&z, Z_FINISH);
  out.resize(z.total_out);
  deflateEnd(&z);
  return out;
}

std::string zip(const std::vector<Entry>& entries, bool zip64, const std::string& comment = "") {
  std::string b, central;
  for (const Entry& e : entries) {
    const std::string body = e.deflate ? deflated(e.data) : e.data;
    const uint32_t crc = crc32_ieee(e.data.data(), e.data.size());
    const uint64_t local = b.size();
    le(b, 0x04034b50, 4), le(b, 20, 2), le(b, 0, 2), le(b, e.deflate ? 8 : 0, 2), le(b, 0, 4);
    le(b, crc, 4), le(b, body.size(), 4), le(b, e.data.size(), 4), le(b, e.name.size(), 2), le(b, 0, 2);
    b += e.name + body;
    le(central, 0x02014b50, 4), le(central, 20, 2), le(central, 20, 2), le(central, 0, 2);
    le(central, e.deflate ? 8 : 0, 2), le(central, 0, 4), le(central, crc, 4), le(central, body.size(), 4);
    le(central, e.data.size(), 4), le(central, e.name.size(), 2), le(central, 0, 2), le(central, 0, 2);
    le(central, 0, 2), le(central, 0, 2), le(central, 0, 4), le(central, local, 4);
    central += e.name;
  }
  const uint64_t cd_offset = b.size();
  b += central;
  if (zip64) {
    const uint64_t z = b.size();
    le(b, 0x06064b50, 4), le(b, 44, 8), le(b, 45, 2), le(b, 45, 2), le(b, 0, 4), le(b, 0, 4);
    le(b, entries.size(), 8), le(b, entries.size(), 8), le(b, central.size(), 8), le(b, cd_offset, 8);
    le(b, 0x07064b50, 4), le(b, 0, 4), le(b, z, 8), le(b, 1, 4);
  }
  le(b, 0x06054b50, 4), le(b, 0, 2), le(b, 0, 2), le(b, entries.size(), 2), le(b, entries.size(), 2);
  le(b, central.size(), 4), le(b, cd_offset, 4), le(b, comment.size(), 2);
  return b + comment;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const std::string dir = std::string(argv[1]) + "/";
  std::string weights;
  for (int i = 0; i < 256; ++i) weights += char(i * 7 + 3);
  const std::vector<Entry> torch_like = {{"archive/data.pkl", std::string("\x80\x02}q\x00.", 6), false},
                                         {"archive/code/__torch__.py", std::string(300, 'x') + "def f(): pass\n", true},
                                         {"archive/data/0", weights, false},
                                         {"archive/version", "3\n", false}};
  const std::vector<std::pair<std::string, std::string>> seeds = {
      {"torch_like_zip64.pt", zip(torch_like, true)},
      {"torch_like.pt", zip(torch_like, false)},
      {"commented.pt", zip({{"a", "hello", false}}, false, "a comment")},
      {"deflated_only.pt", zip({{"b", std::string(1000, 'q'), true}}, true)}};
  for (const auto& [name, bytes] : seeds) {
    verify_zip(bytes, name);  // a seed the verifier refuses would start the fuzzer off the format
    write_file_atomically(dir + name, bytes);
  }
  return 0;
}
