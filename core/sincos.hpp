#pragma once
// sin(2πt) and cos(2πt) with the angle t given in turns. Range reduction in turns is exact
// (t − q/4 for the nearest quarter turn q), so short polynomials on |x| <= π/4 suffice:
// float: |error| < 2e-7 (Cephes' minimax coefficients), double: |error| < 3e-14 (Taylor).
// The quadrant comes from the low bits of the rounding sum t·4 + 1.5·2^p, and is applied by a
// select and a sign-bit flip: branch-free, so the caller's loops vectorise.
#include <bit>
#include <cstdint>

namespace sapps {
// Tagged by instruction set: units compiled with AVX-512 (the readout kernel) get their own copy.
#if defined(__AVX512F__)
inline namespace isa_avx512 {
#else
inline namespace isa_base {
#endif

template <typename Real>
struct SincosTraits;

template <>
struct SincosTraits<float> {
  using Bits = uint32_t;
  static constexpr float magic = 12582912.0f;  // 1.5 · 2^23: adding it rounds to an integer
  static constexpr int sign_shift = 30;        // bit 1 of the quadrant -> the sign bit
};
template <>
struct SincosTraits<double> {
  using Bits = uint64_t;
  static constexpr double magic = 6755399441055744.0;  // 1.5 · 2^52
  static constexpr int sign_shift = 62;
};

// Valid for |t| < 2^20 turns (float) or 2^49 turns (double).
template <typename Real>
[[gnu::always_inline]] inline void sincos_turns(Real t, Real& sin_out, Real& cos_out) {
  using Traits = SincosTraits<Real>;
  using Bits = typename Traits::Bits;
  const Real rounded = t * Real(4) + Traits::magic;
  const Real q = rounded - Traits::magic;  // nearest integer number of quarter turns
  const Real x = (t * Real(4) - q) * Real(1.5707963267948966);  // |x| <= π/4
  const Real x2 = x * x;
  Real s, c;
  if constexpr (sizeof(Real) == 4) {
    s = x + x * x2 * (Real(-1.6666654611e-1) + x2 * (Real(8.3321608736e-3) + x2 * Real(-1.9515295891e-4)));
    c = Real(1) + x2 * (Real(-0.5) + x2 * (Real(4.166664568298827e-2) + x2 * (Real(-1.388731625493765e-3) + x2 * Real(2.443315711809948e-5))));
  } else {
    // Taylor through x^13 and x^14: the first omitted terms are below 2.1e-14 and 1.1e-15 at π/4.
    s = x + x * x2 * (-1.0 / 6 + x2 * (1.0 / 120 + x2 * (-1.0 / 5040 + x2 * (1.0 / 362880 + x2 * (-1.0 / 39916800 + x2 * (1.0 / 6227020800.0))))));
    c = 1 + x2 * (-0.5 + x2 * (1.0 / 24 + x2 * (-1.0 / 720 + x2 * (1.0 / 40320 + x2 * (-1.0 / 3628800 + x2 * (1.0 / 479001600.0 + x2 * (-1.0 / 87178291200.0)))))));
  }
  // Quadrant q mod 4 from the low mantissa bits (two's complement, so negative q works):
  // (sin, cos) -> {(s,c), (c,-s), (-s,-c), (-c,s)}.
  const Bits qb = std::bit_cast<Bits>(rounded);
  const bool swap = (qb & 1) != 0;
  const Bits sign_s = (qb & 2) << Traits::sign_shift;
  const Bits sign_c = ((qb + 1) & 2) << Traits::sign_shift;
  sin_out = std::bit_cast<Real>(std::bit_cast<Bits>(swap ? c : s) ^ sign_s);
  cos_out = std::bit_cast<Real>(std::bit_cast<Bits>(swap ? s : c) ^ sign_c);
}

}  // inline namespace
}  // namespace sapps
