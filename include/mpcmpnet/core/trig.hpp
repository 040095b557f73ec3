#pragma once
// sin and cos of one angle from one polynomial evaluation, written once for a double and for
// four lanes (simd::f64x4). libm's sincos has no four-lane form that matches it bit for bit,
// so dynamics that call libm cannot run their CEM rollouts four samples per register
// (system.hpp, HasLaneStep). This one uses only IEEE add, subtract and multiply (the build
// disables FMA contraction), so lane j equals the scalar result bit for bit, and a system that
// uses it everywhere (its StepCache) gets a lane step that replays exactly.
//
// Method (Cephes sin.c, S. L. Moshier): x = k·π/2 + r with k the nearest integer to x·2/π,
// found by the 1.5·2^52 rounding trick (its low bits are k mod 4); π/2 in three parts
// (Cody–Waite) so r is exact for |x| < 2^20 or so; minimax polynomials for sin and cos on
// [−π/4, π/4]; the quadrant picks and signs them. Error at most 2 ulp against libm (tests:
// Trig.*). NaN and ±∞ give NaN.
#include <concepts>
#include <cstdint>
#include <cstring>

#include "mpcmpnet/core/simd.hpp"

namespace mpcmpnet {

template <class T>
struct SinCos {
  T sin, cos;
};

namespace trig_detail {

inline constexpr double kTwoOverPi = 0.63661977236758134308;
inline constexpr double kRoundMagic = 6755399441055744.0;  // 1.5·2^52
inline constexpr double kPio2Hi = 1.57079625129699707031;  // π/2 = hi + mid + lo
inline constexpr double kPio2Mid = 7.54978941586159635336e-8;
inline constexpr double kPio2Lo = 5.39030285815811905290e-15;
inline constexpr double kSin[6] = {1.58962301576546568060e-10, -2.50507477628578072866e-8,
                                   2.75573136213857245213e-6,  -1.98412698295895385996e-4,
                                   8.33333333332211858878e-3,  -1.66666666666666307295e-1};
inline constexpr double kCos[6] = {-1.13585365213876817300e-11, 2.08757008419747316778e-9,
                                   -2.75573141792967388112e-7,  2.48015872888517045348e-5,
                                   -1.38888888888730564116e-3,  4.16666666666665929218e-2};

// The low bits of the rounded value (k mod 4 in the two lowest).
inline std::int64_t low_bits(double v) {
  std::int64_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}
inline simd::mask4 low_bits(simd::f64x4 v) {
  return (simd::mask4)v;
}

inline double pick(bool m, double a, double b) {
  return m ? a : b;
}
inline simd::f64x4 pick(simd::mask4 m, simd::f64x4 a, simd::f64x4 b) {
  return simd::select(m, a, b);
}

}  // namespace trig_detail

// Always inlined: it runs in the innermost step loops, where a step that calls it several times
// would otherwise let GCC's size heuristics make it an out-of-line call (docs/PLANNERS.md).
template <class T>
requires std::same_as<T, double> || std::same_as<T, simd::f64x4>
[[gnu::always_inline]] inline SinCos<T> sincos_poly(T x) {
  using namespace trig_detail;
  const T shifted = x * kTwoOverPi + kRoundMagic;  // two roundings: the product, then to integer
  const T k = shifted - kRoundMagic;
  const auto q = low_bits(shifted);
  const T r = ((x - k * kPio2Hi) - k * kPio2Mid) - k * kPio2Lo;
  const T z = r * r;
  T ps = kSin[0] * z + kSin[1];
  T pc = kCos[0] * z + kCos[1];
  for (int i = 2; i < 6; ++i) {
    ps = ps * z + kSin[i];
    pc = pc * z + kCos[i];
  }
  const T s = r + r * z * ps;
  const T c = (1.0 - 0.5 * z) + z * z * pc;
  // Quadrant q mod 4: sin = s, c, −s, −c; cos = c, −s, −c, s.
  const auto odd = (q & 1) != 0, neg_sin = (q & 2) != 0, neg_cos = ((q + 1) & 2) != 0;
  const T sn = pick(odd, c, s), cs = pick(odd, s, c);
  return {pick(neg_sin, -sn, sn), pick(neg_cos, -cs, cs)};
}

}  // namespace mpcmpnet
