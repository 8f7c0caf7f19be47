#pragma once
// Reading and writing NumPy .npy files (format 1.0-3.0, little-endian float64/float32, C order).
// Every malformed input gives a FileError naming the file and the byte offset.
#include <cstdint>
#include <string>
#include <vector>

namespace sapps {

struct NpyArray {
  std::vector<int64_t> shape;
  std::vector<double> data;  // converted to double, C order
};

// Loads a .npy of dtype <f8 or <f4, C order. Throws FileError on any defect.
NpyArray load_npy(const std::string& path);
// Parses .npy bytes already in memory; `name` is used in error messages.
NpyArray parse_npy(const std::string& bytes, const std::string& name);
// Writes a float64 C-order array atomically (temporary file, then rename).
void save_npy(const std::string& path, const std::vector<int64_t>& shape, const double* data);

}  // namespace sapps
