#pragma once
// Four doubles per register (GCC vector extensions; AVX2 where the build targets it) for the
// lane kernels: every operation here is an elementwise IEEE operation (add, mul, div, sqrt,
// compare, select), so lane j of a result equals the scalar computation on lane j bit for bit
// (the build disables FMA contraction). No transcendental functions: those differ from libm.
#include <array>
#include <cstddef>
#include <cstdint>

#if defined(__AVX__)
#include <immintrin.h>
#endif

namespace mpcmpnet::simd {

inline constexpr int kLanes = 4;
using f64x4 = double __attribute__((vector_size(32)));
using mask4 = std::int64_t __attribute__((vector_size(32)));  // all ones (true) or zero per lane

inline f64x4 broadcast(double v) {
  return f64x4{v, v, v, v};
}

inline f64x4 sqrt(f64x4 v) {
#if defined(__AVX__)
  return _mm256_sqrt_pd(v);
#else
  for (int j = 0; j < kLanes; ++j) v[j] = __builtin_sqrt(v[j]);
  return v;
#endif
}

// |v|: clears the sign bit, exactly std::fabs per lane.
inline f64x4 abs(f64x4 v) {
  return (f64x4)((mask4)v & 0x7fff'ffff'ffff'ffffLL);  // same-size vector cast: the bits
}

inline f64x4 select(mask4 m, f64x4 a, f64x4 b) {
  return m ? a : b;
}

// Whether some lane of m is set.
inline bool any(mask4 m) {
#if defined(__AVX__)
  return _mm256_movemask_pd((__m256d)m) != 0;
#else
  return (m[0] | m[1] | m[2] | m[3]) != 0;
#endif
}

// std::max(a, b) and std::min(a, b) per lane, the same comparison, so NaN cases match too.
inline f64x4 max(f64x4 a, f64x4 b) {
  return select(a < b, b, a);
}
inline f64x4 min(f64x4 a, f64x4 b) {
  return select(b < a, b, a);
}

// Lanes whose point lies in the closed box [lo, hi] in every component (NaN is outside): the
// lane form of a system's in_bounds.
template <std::size_t D>
inline mask4 in_box(const f64x4* x, const std::array<double, D>& lo,
                    const std::array<double, D>& hi) {
  mask4 ok = ~mask4{};
  for (std::size_t i = 0; i < D; ++i) ok &= (x[i] >= lo[i]) & (x[i] <= hi[i]);
  return ok;
}

}  // namespace mpcmpnet::simd
