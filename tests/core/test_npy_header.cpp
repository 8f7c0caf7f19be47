// The .npy header dict is parsed as the dict it is: a key given twice (numpy would silently take the
// last), an unknown key or text after the dict is refused with the byte offset where it starts.
#include <gtest/gtest.h>

#include <string>

#include "core/error.hpp"
#include "core/npy.hpp"

namespace sapps {
namespace {

// A version-1 .npy with this header dict (padded as numpy pads it) and data_bytes zero bytes.
std::string npy_with_header(const std::string& dict, size_t data_bytes) {
  std::string header = dict;
  while ((10 + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::string b = "\x93NUMPY";
  b += char(1);
  b += char(0);
  b += char(header.size() & 0xFF);
  b += char(header.size() >> 8);
  return b + header + std::string(data_bytes, '\0');
}

std::string error_of(const std::string& bytes) {
  try {
    parse_npy(bytes, "h.npy");
  } catch (const FileError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(NpyHeader, DuplicateShapeIsRefusedAtItsOffset) {
  const std::string dict = "{'descr': '<f8', 'fortran_order': False, 'shape': (2,), 'shape': (3,), }";
  // Offset of the second 'shape' in the file: 10 bytes of preamble, then the dict.
  const size_t at = 10 + dict.rfind("'shape'");
  const std::string e = error_of(npy_with_header(dict, 24));
  EXPECT_NE(e.find("h.npy: byte " + std::to_string(at) + ":"), std::string::npos) << e;
  EXPECT_NE(e.find("duplicate key 'shape'"), std::string::npos) << e;
}

TEST(NpyHeader, AnyDuplicateKeyIsRefused) {
  const std::string dict = "{'descr': '<f4', 'fortran_order': False, \"descr\": '<f8', 'shape': (1,), }";
  const std::string e = error_of(npy_with_header(dict, 8));
  EXPECT_NE(e.find("byte " + std::to_string(10 + dict.find("\"descr\"")) + ":"), std::string::npos) << e;
  EXPECT_NE(e.find("duplicate key 'descr'"), std::string::npos) << e;
}

TEST(NpyHeader, UnknownKeysAndTrailingTextAreRefused) {
  EXPECT_NE(error_of(npy_with_header("{'descr': '<f8', 'fortran_order': False, 'shape': (), 'x': 1}", 8))
                .find("unexpected key 'x'"),
            std::string::npos);
  EXPECT_NE(error_of(npy_with_header("{'descr': '<f8', 'fortran_order': False, 'shape': ()} junk", 8))
                .find("after the header dict"),
            std::string::npos);
  // A key named inside another value is not that key (the old search found 'shape' anywhere).
  EXPECT_NE(error_of(npy_with_header("{'descr': \"'shape': (1,)\", 'fortran_order': False}", 8))
                .find("header has no 'shape' entry"),
            std::string::npos);
}

TEST(NpyHeader, WhatNumpyWritesStillLoads) {
  // Any key order, either quote, a one-entry tuple with its comma, a 0-d array, no trailing comma.
  const NpyArray a = parse_npy(npy_with_header("{\"shape\": (3,), 'fortran_order': False, 'descr': '<f4'}", 12), "ok");
  EXPECT_EQ(a.shape, (std::vector<int64_t>{3}));
  EXPECT_EQ(a.data.size(), 3u);
  const NpyArray s = parse_npy(npy_with_header("{'descr': '<f8', 'fortran_order': False, 'shape': (), }", 8), "ok");
  EXPECT_TRUE(s.shape.empty());
  EXPECT_EQ(s.data.size(), 1u);
  const NpyArray m = parse_npy(npy_with_header("{'descr':'<f8','fortran_order':False,'shape':( 2 , 0 )}", 0), "ok");
  EXPECT_EQ(m.shape, (std::vector<int64_t>{2, 0}));
}

TEST(NpyHeader, ShapeEntriesOutOfRangeAreRefused) {
  EXPECT_NE(error_of(npy_with_header("{'descr': '<f8', 'fortran_order': False, 'shape': (0, 99999999999999999999)}", 0))
                .find("shape entry"),
            std::string::npos);
  EXPECT_NE(error_of(npy_with_header("{'descr': '<f8', 'fortran_order': False, 'shape': (-1,)}", 0)).find("shape entry"),
            std::string::npos);
}

}  // namespace
}  // namespace sapps
