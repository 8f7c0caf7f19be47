#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>

#include "core/error.hpp"
#include "core/float16.hpp"
#include "core/npy.hpp"
#include "core/rng.hpp"
#include "core/sincos.hpp"
#include "core/thread_pool.hpp"

namespace sapps {
namespace {

std::string npy_bytes(const std::string& header_dict, size_t data_bytes, int version = 1) {
  std::string header = header_dict;
  while ((10 + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::string b = "\x93NUMPY";
  b += char(version);
  b += char(0);
  b += char(header.size() & 0xFF);
  b += char(header.size() >> 8);
  b += header;
  b += std::string(data_bytes, '\0');
  return b;
}

TEST(Npy, ReadsTheFixtureScreen) {
  const auto a = load_npy(std::string(SAPPS_TEST_DATA) + "/ao-reference/screen_101.npy");
  EXPECT_EQ(a.shape, (std::vector<int64_t>{240, 240}));
  EXPECT_EQ(a.data.size(), 57600u);
}

TEST(Npy, RoundTripIsExact) {
  const std::string path = testing::TempDir() + "/round_trip.npy";
  std::vector<double> v = {1.5, -2.25, 1e-300, 3.141592653589793, 0, 7};
  save_npy(path, {2, 3}, v.data());
  const auto a = load_npy(path);
  EXPECT_EQ(a.shape, (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(a.data, v);
}

void expect_file_error(const std::string& bytes, const std::string& needle) {
  try {
    parse_npy(bytes, "bad.npy");
    FAIL() << "accepted: " << needle;
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bad.npy: byte"), std::string::npos) << e.what();
  }
}

TEST(Npy, MalformedFilesGiveClearErrors) {
  expect_file_error("hello", "magic");
  expect_file_error(npy_bytes("{'descr': '<i4', 'fortran_order': False, 'shape': (2, 2), }", 16), "dtype");
  expect_file_error(npy_bytes("{'descr': '<f8', 'fortran_order': True, 'shape': (2, 2), }", 32), "fortran_order");
  expect_file_error(npy_bytes("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 2), }", 31), "truncated");
  expect_file_error(npy_bytes("{'descr': '<f8', 'fortran_order': False, 'shape': (2, x), }", 32), "shape entry");
  expect_file_error(npy_bytes("{'descr': '<f8', 'fortran_order': False, }", 8), "shape");
  expect_file_error(npy_bytes("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 2), }", 40), "trailing");
  expect_file_error(npy_bytes("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 2), }", 32, 9), "version");
  std::string cut = npy_bytes("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 2), }", 32);
  cut.resize(20);
  expect_file_error(cut, "header");
  EXPECT_THROW(load_npy("/nonexistent/file.npy"), FileError);
}

TEST(Float16, RoundsToNearestEvenLikeNumpy) {
  EXPECT_EQ(float16_bits(1.0), 0x3C00);
  EXPECT_EQ(float16_bits(65504.0), 0x7BFF);
  EXPECT_EQ(float16_bits(65520.0), 0x7C00);  // rounds to infinity
  EXPECT_EQ(float16_bits(-2.0), 0xC000);
  EXPECT_EQ(float16_value(0x0001), std::ldexp(1.0, -24));  // smallest subnormal
  // 1 + 2^-11 is a tie between 1 and 1 + 2^-10: to even (1).
  EXPECT_EQ(float16_bits(1.0 + std::ldexp(1.0, -11)), 0x3C00);
  EXPECT_EQ(float16_bits(1.0 + 3 * std::ldexp(1.0, -11)), 0x3C02);
  // Fixture values (obs_max of the reference).
  EXPECT_EQ(round_to_float16(3.017523444444451), 3.017578125);
  EXPECT_EQ(round_to_float16(0.0009570571421882173), 0.0009570121765136719);
  // Every binary16 value decodes and re-encodes to itself.
  for (uint32_t h = 0; h < 0x7C00; ++h) EXPECT_EQ(float16_bits(float16_value(uint16_t(h))), h);
}

TEST(Sincos, TurnsAreAccurate) {
  double worst_f = 0, worst_d = 0;
  for (int i = -200000; i <= 200000; ++i) {
    const double t = i * 1.2345e-4;
    float sf, cf;
    double sd, cd;
    sincos_turns(float(t), sf, cf);
    sincos_turns(t, sd, cd);
    const double a = 2 * M_PI * double(float(t));
    worst_f = std::max({worst_f, std::fabs(sf - std::sin(a)), std::fabs(cf - std::cos(a))});
    worst_d = std::max({worst_d, std::fabs(sd - std::sin(2 * M_PI * t)), std::fabs(cd - std::cos(2 * M_PI * t))});
  }
  EXPECT_LT(worst_f, 1e-6);
  EXPECT_LT(worst_d, 1e-13);
}

TEST(Rng, StreamsAreReproducibleAndDistinct) {
  Rng a(5, 0), b(5, 0), c(5, 1), d(6, 0);
  for (int i = 0; i < 100; ++i) {
    const uint64_t x = a.next_u64();
    EXPECT_EQ(x, b.next_u64());
    EXPECT_NE(x, c.next_u64());
    EXPECT_NE(x, d.next_u64());
  }
}

TEST(Rng, NormalAndPoissonMoments) {
  Rng r(1);
  double s = 0, s2 = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = r.normal();
    s += x;
    s2 += x * x;
  }
  EXPECT_NEAR(s / n, 0.0, 0.01);
  EXPECT_NEAR(s2 / n, 1.0, 0.01);
  for (double mean : {3.0, 50.0, 2e6}) {
    double m = 0, v = 0;
    const int k = 20000;
    std::vector<double> xs(k);
    for (auto& x : xs) x = r.poisson(mean), m += x;
    m /= k;
    for (double x : xs) v += (x - m) * (x - m);
    v /= k;
    EXPECT_NEAR(m, mean, 5 * std::sqrt(mean / k)) << mean;
    EXPECT_NEAR(v / mean, 1.0, 0.05) << mean;
  }
}

TEST(ThreadPool, RunsEveryIndexOnce) {
  ThreadPool pool(2);
  std::vector<int> hits(1000, 0);
  pool.parallel_for(1000, [&](int i) { hits[i] += 1; });
  for (int h : hits) EXPECT_EQ(h, 1);
}

}  // namespace
}  // namespace sapps
