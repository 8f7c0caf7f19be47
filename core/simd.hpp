#pragma once
// AVX2 + FMA vectors by element type, for kernels written once for float and double (the screen
// extrusion and shift of optics/infinite_screen): Simd<Real>::V holds kWidth elements. Available
// where the translation unit is compiled with AVX and FMA (the project's -mavx2 -mfma baseline).
#if defined(__AVX__) && defined(__FMA__)
#include <immintrin.h>

namespace sapps {

template <class Real>
struct Simd;

// One specialisation per element type, the intrinsics' suffix (ps | pd) and broadcast (ss | sd).
#define SAPPS_SIMD_AVX2(Real, Vector, width, sfx, scalar_sfx)                                   \
  template <>                                                                                \
  struct Simd<Real> {                                                                        \
    using V = Vector;                                                                        \
    static constexpr int kWidth = width;                                                     \
    static V load(const Real* p) { return _mm256_load_##sfx(p); }                            \
    static V loadu(const Real* p) { return _mm256_loadu_##sfx(p); }                          \
    static void store(Real* p, V v) { _mm256_store_##sfx(p, v); }                            \
    static void storeu(Real* p, V v) { _mm256_storeu_##sfx(p, v); }                          \
    static V sub(V a, V b) { return _mm256_sub_##sfx(a, b); }                                \
    static V broadcast(const Real* p) { return _mm256_broadcast_##scalar_sfx(p); }           \
    static V set1(Real x) { return _mm256_set1_##sfx(x); }                                   \
    static V mul(V a, V b) { return _mm256_mul_##sfx(a, b); }                                \
    static V fma(V a, V b, V c) { return _mm256_fmadd_##sfx(a, b, c); }                      \
  };
SAPPS_SIMD_AVX2(float, __m256, 8, ps, ss)
SAPPS_SIMD_AVX2(double, __m256d, 4, pd, sd)
#undef SAPPS_SIMD_AVX2

}  // namespace sapps
#endif
