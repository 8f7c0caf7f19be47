// Writes the .npy fuzzer's starting corpus: what save_npy writes, and float32, format 2.0 / 3.0,
// 0-d and empty arrays, double quotes and reordered keys, as numpy may write them.
#include <string>
#include <vector>

#include "core/atomic_file.hpp"
#include "core/npy.hpp"

using namespace sapps;

// A .npy of this header dict and data_bytes bytes, padded as numpy pads it.
static std::string npy(const std::string& dict, size_t data_bytes, int version = 1) {
  const size_t pre = version == 1 ? 10 : 12;
  std::string header = dict;
  while ((pre + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::string b = "\x93NUMPY";
  b += char(version);
  b += char(0);
  for (size_t i = 0; i < pre - 8; ++i) b += char((header.size() >> (8 * i)) & 0xFF);
  b += header;
  for (size_t i = 0; i < data_bytes; ++i) b += char(i * 37);
  return b;
}

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const std::string dir = std::string(argv[1]) + "/";
  const std::vector<double> v = {1.5, -2.25, 1e-300, 3.141592653589793, 0, 7};
  save_npy(dir + "saved_2x3.npy", {2, 3}, v.data());
  save_npy(dir + "saved_6.npy", {6}, v.data());
  save_npy(dir + "saved_scalar.npy", {}, v.data());
  write_file_atomically(dir + "f4.npy", npy("{'descr': '<f4', 'fortran_order': False, 'shape': (3, 1), }", 12));
  write_file_atomically(dir + "v2.npy", npy("{'descr': '<f8', 'fortran_order': False, 'shape': (2,), }", 16, 2));
  write_file_atomically(dir + "v3.npy", npy("{'descr': '<f8', 'fortran_order': False, 'shape': (1, 1, 1), }", 8, 3));
  write_file_atomically(dir + "empty.npy", npy("{'descr': '<f8', 'fortran_order': False, 'shape': (0, 4), }", 0));
  write_file_atomically(dir + "quotes.npy", npy("{\"shape\": (2,), \"fortran_order\": False, \"descr\": \"<f4\"}", 8));
  write_file_atomically(dir + "struct.npy", npy("{'descr': [('a', '<f8'), ('b', '<i4')], 'fortran_order': False, 'shape': (1,), }", 12));
  return 0;
}
