#pragma once
// IEEE binary16 rounding (round to nearest, ties to even), done from the float64 value directly
// as numpy does for float64 -> float16 (no double rounding through float32).
#include <cmath>
#include <cstdint>
#include <cstring>

namespace sapps {

// Encodes a double as binary16 bits.
inline uint16_t float16_bits(double value) {
  uint64_t bits;
  std::memcpy(&bits, &value, sizeof bits);
  const uint16_t sign = uint16_t((bits >> 48) & 0x8000u);
  const double a = std::fabs(value);
  if (std::isnan(value)) return sign | 0x7E00u;
  if (a >= 65520.0) return sign | 0x7C00u;  // overflows to infinity
  if (a < 0x1.0p-14) {
    // Subnormal: units of 2^-24, rounded to nearest even.
    const double q = std::nearbyint(a * 0x1.0p24);  // default rounding mode is to-nearest-even
    return sign | uint16_t(q);
  }
  int exponent;
  const double mantissa = std::frexp(a, &exponent);  // a = mantissa * 2^exponent, mantissa in [0.5,1)
  double q = std::nearbyint(std::ldexp(mantissa, 11));  // 11 significant bits
  if (q >= 2048.0) {
    q /= 2;
    exponent += 1;
  }
  const int biased = exponent - 1 + 15;
  if (biased >= 31) return sign | 0x7C00u;
  return sign | uint16_t(biased << 10) | uint16_t(uint32_t(q) & 0x3FFu);
}

// Decodes binary16 bits to a double (exact).
inline double float16_value(uint16_t h) {
  const int sign = (h & 0x8000u) ? -1 : 1;
  const int e = (h >> 10) & 0x1F;
  const int m = h & 0x3FF;
  if (e == 0) return sign * std::ldexp(double(m), -24);
  if (e == 31) return m ? NAN : sign * INFINITY;
  return sign * std::ldexp(double(m + 1024), e - 25);
}

// The double that a float16 cast of `value` represents.
inline double round_to_float16(double value) { return float16_value(float16_bits(value)); }

}  // namespace sapps
