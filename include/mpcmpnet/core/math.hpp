#pragma once
#include <algorithm>
#include <cmath>
#include <numbers>

#include "mpcmpnet/core/simd.hpp"

namespace mpcmpnet {

inline constexpr double kPi = std::numbers::pi;

// "If θ < −π add 2π, else if θ > π subtract 2π" — a single correction, exactly as the
// dynamics are specified (docs/SYSTEMS.md, Conventions; one Euler step never moves an angle by
// more than 2π).
inline double wrap_angle_once(double a) {
  if (a < -kPi) return a + 2 * kPi;
  if (a > kPi) return a - 2 * kPi;
  return a;
}
// The same per lane, the same comparisons and additions.
inline simd::f64x4 wrap_angle_once(simd::f64x4 a) {
  return simd::select(a < -kPi, a + 2 * kPi, simd::select(a > kPi, a - 2 * kPi, a));
}

// Full wrap into [−π, π] for arbitrary inputs (sampling, metrics).
inline double wrap_angle(double a) {
  if (a >= -kPi && a <= kPi) return a;
  a = std::fmod(a + kPi, 2 * kPi);
  if (a < 0) a += 2 * kPi;
  return a - kPi;
}

// |a − b| on the circle, in [0, π], symmetric in a and b. Wrapped angles are at most 2π apart,
// so the usual case needs no fmod (which a nearest-neighbour search would pay per candidate).
inline double angle_distance(double a, double b) {
  double d = std::fabs(a - b);
  if (d > 2 * kPi) d = std::fmod(d, 2 * kPi);  // exact
  return d <= kPi ? d : 2 * kPi - d;
}

inline double clip(double v, double lo, double hi) {
  return std::min(std::max(v, lo), hi);
}
// The same per lane, the same comparisons (simd::max and min are std::max and std::min).
inline simd::f64x4 clip(simd::f64x4 v, double lo, double hi) {
  return simd::min(simd::max(v, simd::broadcast(lo)), simd::broadcast(hi));
}

}  // namespace mpcmpnet
