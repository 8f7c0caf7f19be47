#include "core/npy.hpp"

#include <charconv>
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

// The header dict, parsed as the Python literal it is: {'key': value, ...} with string keys, then
// only padding. A value is a string, True/False, or any bracketed or bare text up to the next
// top-level ',' or '}' (checked per key afterwards). Offsets are absolute byte offsets in the file.
struct HeaderValue {
  std::string text;  // a string's contents, else the raw text
  bool is_string = false;
  size_t offset = 0;
  bool present = false;
};

class HeaderParser {
 public:
  HeaderParser(const std::string& header, size_t start, const std::string& name)
      : h_(header), start_(start), name_(name) {}

  // descr, fortran_order, shape; each at most once and nothing else (numpy's own reader refuses
  // other keys; a duplicate it would silently resolve to the last).
  void parse(HeaderValue& descr, HeaderValue& fortran, HeaderValue& shape) {
    skip_space();
    if (!eat('{')) fail(name_, at(), "header is not a Python dict literal");
    skip_space();
    while (!eat('}')) {
      const size_t key_at = at();
      if (!is_quote()) fail(name_, key_at, "header dict key is not a string");
      const std::string key = string_literal();
      HeaderValue* slot = key == "descr" ? &descr : key == "fortran_order" ? &fortran : key == "shape" ? &shape : nullptr;
      if (!slot) fail(name_, key_at, "unexpected key '" + key + "' in the header (a .npy header has descr, fortran_order, shape)");
      if (slot->present) fail(name_, key_at, "duplicate key '" + key + "' in the header");
      skip_space();
      if (!eat(':')) fail(name_, at(), "header entry '" + key + "' has no ':'");
      skip_space();
      *slot = value();
      skip_space();
      if (eat(',')) {
        skip_space();
      } else if (pos_ >= h_.size() || h_[pos_] != '}') {
        fail(name_, at(), "header dict entries must be separated by ','");
      }
    }
    skip_space();
    if (pos_ != h_.size()) fail(name_, at(), "text after the header dict");
  }

 private:
  size_t at() const { return start_ + pos_; }
  bool is_quote() const { return pos_ < h_.size() && (h_[pos_] == '\'' || h_[pos_] == '"'); }
  bool eat(char c) {
    if (pos_ < h_.size() && h_[pos_] == c) return ++pos_, true;
    return false;
  }
  void skip_space() {
    while (pos_ < h_.size() && (h_[pos_] == ' ' || h_[pos_] == '\t' || h_[pos_] == '\n' || h_[pos_] == '\r')) ++pos_;
  }
  // 'text' or "text"; no escapes (numpy writes none in the keys or the dtypes read here).
  std::string string_literal() {
    const size_t open = pos_;
    const char q = h_[pos_++];
    const size_t close = h_.find(q, pos_);
    if (close == std::string::npos) fail(name_, start_ + open, "unterminated string in the header");
    const std::string s = h_.substr(pos_, close - pos_);
    if (s.find('\\') != std::string::npos) fail(name_, start_ + open, "escape sequence in a header string");
    pos_ = close + 1;
    return s;
  }
  HeaderValue value() {
    HeaderValue v;
    v.present = true;
    v.offset = at();
    if (is_quote()) {
      v.is_string = true;
      v.text = string_literal();
      return v;
    }
    int depth = 0;
    const size_t begin = pos_;
    for (; pos_ < h_.size(); ++pos_) {
      const char c = h_[pos_];
      if (c == '\'' || c == '"') {  // a string inside a list or tuple: its commas are not separators
        string_literal();
        --pos_;
        continue;
      }
      if (c == '(' || c == '[' || c == '{') ++depth;
      if (c == ')' || c == ']' || c == '}') {
        if (depth == 0) break;
        --depth;
      }
      if (depth == 0 && c == ',') break;
    }
    if (depth != 0) fail(name_, v.offset, "unbalanced brackets in the header");
    v.text = h_.substr(begin, pos_ - begin);
    while (!v.text.empty() && (v.text.back() == ' ' || v.text.back() == '\t' || v.text.back() == '\n' || v.text.back() == '\r'))
      v.text.pop_back();
    if (v.text.empty()) fail(name_, v.offset, "header entry has no value");
    return v;
  }

  const std::string& h_;
  size_t start_, pos_ = 0;
  const std::string& name_;
};

std::string shown(const HeaderValue& v) { return v.is_string ? "'" + v.text + "'" : v.text; }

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
  HeaderValue descr, fortran, shape;
  HeaderParser(header, header_start, name).parse(descr, fortran, shape);
  for (const auto& [v, key] : {std::pair{&descr, "descr"}, {&fortran, "fortran_order"}, {&shape, "shape"}})
    if (!v->present) fail(name, header_start, std::string("header has no '") + key + "' entry");

  size_t item = 0;
  if (descr.is_string && descr.text == "<f8") item = 8;
  else if (descr.is_string && descr.text == "<f4") item = 4;
  else fail(name, descr.offset, "dtype " + shown(descr) + " not supported (need '<f8' or '<f4')");

  if (fortran.is_string || fortran.text != "False")
    fail(name, fortran.offset, "fortran_order " + shown(fortran) + " not supported (need False)");

  const std::string& st = shape.text;
  if (shape.is_string || st.size() < 2 || st.front() != '(' || st.back() != ')')
    fail(name, shape.offset, "shape " + shown(shape) + " is not a tuple");
  NpyArray out;
  size_t count = 1;
  // Entries separated by ',', a trailing ',' allowed ("(3,)"), none empty.
  for (size_t i = 1; i + 1 < st.size();) {
    while (i + 1 < st.size() && (st[i] == ' ' || st[i] == '\t')) ++i;
    if (i + 1 == st.size()) break;
    size_t j = i;
    while (j + 1 < st.size() && st[j] != ',') ++j;
    size_t e = j;
    while (e > i && (st[e - 1] == ' ' || st[e - 1] == '\t')) --e;
    const std::string tok = st.substr(i, e - i);
    long long d = -1;
    const auto res = std::from_chars(tok.data(), tok.data() + tok.size(), d);
    if (tok.empty() || res.ec != std::errc() || res.ptr != tok.data() + tok.size() || d < 0)
      fail(name, shape.offset + i, "shape entry '" + tok + "' is not a non-negative integer");
    out.shape.push_back(d);
    if (d > 0 && count > (size_t(1) << 40) / size_t(d)) fail(name, shape.offset + i, "shape is too large");
    count *= size_t(d);
    i = j + 1;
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
