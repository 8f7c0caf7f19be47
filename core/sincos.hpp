#pragma once
// sin(2πt) and cos(2πt) with the angle t given in turns. Range reduction in turns is exact
// (t - round(t)), so a short polynomial on |x| <= π/4 is enough:
// float: |error| < 4e-7, double: |error| < 3e-14. Branch-free, so loops over arrays vectorise.
#include <cstdint>

namespace sapps {

template <typename Real>
struct SincosTraits;

template <>
struct SincosTraits<float> {
  static constexpr float magic = 12582912.0f;  // 1.5 * 2^23: adding it rounds to an integer
};
template <>
struct SincosTraits<double> {
  static constexpr double magic = 6755399441055744.0;  // 1.5 * 2^52
};

template <typename Real>
inline void sincos_turns(Real t, Real& sin_out, Real& cos_out) {
  constexpr Real magic = SincosTraits<Real>::magic;
  const Real quarters = t * Real(4);
  const Real q = (quarters + magic) - magic;  // nearest integer number of quarter turns
  const Real f = quarters - q;                // in [-0.5, 0.5] quarter turns
  const Real x = f * Real(1.5707963267948966);
  const Real x2 = x * x;
  Real s, c;
  if constexpr (sizeof(Real) == 4) {
    s = x * (Real(1) + x2 * (Real(-1.0 / 6) + x2 * (Real(1.0 / 120) + x2 * (Real(-1.0 / 5040) + x2 * Real(1.0 / 362880)))));
    c = Real(1) + x2 * (Real(-0.5) + x2 * (Real(1.0 / 24) + x2 * (Real(-1.0 / 720) + x2 * (Real(1.0 / 40320) + x2 * Real(-1.0 / 3628800)))));
  } else {
    s = x * (1 + x2 * (-1.0 / 6 + x2 * (1.0 / 120 + x2 * (-1.0 / 5040 + x2 * (1.0 / 362880 + x2 * (-1.0 / 39916800 + x2 * (1.0 / 6227020800.0 + x2 * (-1.0 / 1307674368000.0))))))));
    c = 1 + x2 * (-0.5 + x2 * (1.0 / 24 + x2 * (-1.0 / 720 + x2 * (1.0 / 40320 + x2 * (-1.0 / 3628800 + x2 * (1.0 / 479001600.0 + x2 * (-1.0 / 87178291200.0 + x2 * (1.0 / 20922789888000.0))))))));
  }
  // Rotate by q quarter turns: (sin, cos) -> q mod 4 of {(s,c), (c,-s), (-s,-c), (-c,s)}.
  const int32_t qi = int32_t(q);  // |t| < 2^29 turns; int32 keeps the loop vectorisable
  // Arithmetic selects (no branches, so the caller's loop vectorises).
  const Real swap = Real(qi & 1);
  const Real sign_s = Real(1 - 2 * ((qi >> 1) & 1));
  const Real sign_c = Real(1 - 2 * (((qi + 1) >> 1) & 1));
  sin_out = sign_s * (swap * c + (Real(1) - swap) * s);  // exact: one term is multiplied by 0
  cos_out = sign_c * (swap * s + (Real(1) - swap) * c);
}

}  // namespace sapps
