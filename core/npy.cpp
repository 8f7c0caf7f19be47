#include "core/npy.hpp"

#include <cstring>
#include <fstream>
#include <sstream>

#include "core/atomic_file.hpp"
#include "core/error.hpp"

namespace sapps {
namespace {

[[noreturn]] void fail(const std::string& name, size_t offset, const std::string& what) {
  throw FileError(name + ": byte " + std::to_string(offset) + ": " + what);
}

// Value text following 'key': in the header dict, up to the next top-level comma or brace.
std::string header_value(const std::string& header, const std::string& key, const std::string& name,
                         size_t header_offset) {
  const std::string quoted1 = "'" + key + "'", quoted2 = "\"" + key + "\"";
  size_t pos = header.find(quoted1);
  if (pos == std::string::npos) pos = header.find(quoted2);
  if (pos == std::string::npos) fail(name, header_offset, "header has no '" + key + "' entry");
  pos = header.find(':', pos);
  if (pos == std::string::npos) fail(name, header_offset + pos, "header entry '" + key + "' has no value");
  ++pos;
  int depth = 0;
  size_t end = pos;
  for (; end < header.size(); ++end) {
    const char c = header[end];
    if (c == '(' || c == '[') ++depth;
    if (c == ')' || c == ']') --depth;
    if (depth == 0 && (c == ',' || c == '}')) break;
    if (depth < 0) break;
  }
  std::string v = header.substr(pos, end - pos);
  const auto b = v.find_first_not_of(" \t"), e = v.find_last_not_of(" \t");
  return b == std::string::npos ? "" : v.substr(b, e - b + 1);
}

}  // namespace

NpyArray parse_npy(const std::string& bytes, const std::string& name) {
  static const char magic[] = "\x93NUMPY";
  if (bytes.size() < 10 || std::memcmp(bytes.data(), magic, 6) != 0)
    fail(name, 0, "not a .npy file (magic string \\x93NUMPY missing)");
  const int major = static_cast<unsigned char>(bytes[6]);
  size_t header_len, header_start;
  if (major == 1) {
    header_len = static_cast<unsigned char>(bytes[8]) | (static_cast<unsigned char>(bytes[9]) << 8);
    header_start = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) fail(name, 8, "truncated header length");
    header_len = 0;
    for (int i = 0; i < 4; ++i) header_len |= size_t(static_cast<unsigned char>(bytes[8 + i])) << (8 * i);
    header_start = 12;
  } else {
    fail(name, 6, "unsupported .npy format version " + std::to_string(major));
  }
  if (header_start + header_len > bytes.size())
    fail(name, header_start, "header of " + std::to_string(header_len) + " bytes runs past the end of the file");
  const std::string header = bytes.substr(header_start, header_len);
  if (header.find('{') == std::string::npos || header.find('}') == std::string::npos)
    fail(name, header_start, "header is not a Python dict literal");

  const std::string descr = header_value(header, "descr", name, header_start);
  size_t item = 0;
  if (descr == "'<f8'" || descr == "\"<f8\"") item = 8;
  else if (descr == "'<f4'" || descr == "\"<f4\"") item = 4;
  else fail(name, header_start, "dtype " + descr + " not supported (need '<f8' or '<f4')");

  const std::string fortran = header_value(header, "fortran_order", name, header_start);
  if (fortran != "False") fail(name, header_start, "fortran_order " + fortran + " not supported (need False)");

  const std::string shape_text = header_value(header, "shape", name, header_start);
  if (shape_text.size() < 2 || shape_text.front() != '(' || shape_text.back() != ')')
    fail(name, header_start, "shape " + shape_text + " is not a tuple");
  NpyArray out;
  std::stringstream ss(shape_text.substr(1, shape_text.size() - 2));
  std::string tok;
  size_t count = 1;
  while (std::getline(ss, tok, ',')) {
    const auto b = tok.find_first_not_of(" "), e = tok.find_last_not_of(" ");
    if (b == std::string::npos) continue;
    tok = tok.substr(b, e - b + 1);
    char* endp = nullptr;
    const long long d = std::strtoll(tok.c_str(), &endp, 10);
    if (*endp != '\0' || d < 0) fail(name, header_start, "shape entry '" + tok + "' is not a non-negative integer");
    out.shape.push_back(d);
    if (d > 0 && count > (size_t(1) << 40) / size_t(d)) fail(name, header_start, "shape is too large");
    count *= size_t(d);
  }
  const size_t data_start = header_start + header_len;
  const size_t need = count * item;
  if (bytes.size() - data_start < need)
    fail(name, bytes.size(), "truncated: " + std::to_string(bytes.size() - data_start) + " data bytes, shape needs " +
                                 std::to_string(need));
  if (bytes.size() - data_start > need)
    fail(name, data_start + need, "has " + std::to_string(bytes.size() - data_start - need) + " trailing bytes");
  out.data.resize(count);
  const char* p = bytes.data() + data_start;
  for (size_t i = 0; i < count; ++i) {
    if (item == 8) {
      std::memcpy(&out.data[i], p + 8 * i, 8);
    } else {
      float f;
      std::memcpy(&f, p + 4 * i, 4);
      out.data[i] = f;
    }
  }
  return out;
}

NpyArray load_npy(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path + ": cannot open for reading");
  std::stringstream buf;
  buf << in.rdbuf();
  return parse_npy(buf.str(), path);
}

void save_npy(const std::string& path, const std::vector<int64_t>& shape, const double* data) {
  std::string shape_text = "(";
  size_t count = 1;
  for (auto d : shape) {
    shape_text += std::to_string(d) + ",";
    count *= size_t(d);
  }
  if (shape.size() > 1) shape_text.pop_back();
  shape_text += ")";
  std::string header = "{'descr': '<f8', 'fortran_order': False, 'shape': " + shape_text + ", }";
  while ((10 + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::string bytes = "\x93NUMPY";
  bytes += char(1);
  bytes += char(0);
  bytes += char(header.size() & 0xFF);
  bytes += char(header.size() >> 8);
  bytes += header;
  bytes.append(reinterpret_cast<const char*>(data), count * 8);
  write_file_atomically(path, bytes);
}

}  // namespace sapps
