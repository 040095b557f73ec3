#pragma once
// Exact collision primitives against axis-aligned boxes. Inline: they run in every integration
// step of every planner.
#include <cmath>

#include "mpcmpnet/core/simd.hpp"
#include "mpcmpnet/world/world.hpp"

namespace mpcmpnet {

// True iff the closed segment (x0,y0)-(x1,y1) intersects the closed axis-aligned rectangle,
// including lying fully inside it (Liang–Barsky clipping).
inline bool segment_hits_rect(double x0, double y0, double x1, double y1, const Box& b) {
  double t0 = 0.0, t1 = 1.0;
  const double dx = x1 - x0, dy = y1 - y0;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {x0 - b.lo[0], b.hi[0] - x0, y0 - b.lo[1], b.hi[1] - y0};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0.0) {
      if (q[i] < 0.0) return false;  // parallel and outside this slab
    } else {
      const double t = q[i] / p[i];
      if (p[i] < 0.0) {
        if (t > t1) return false;
        if (t > t0) t0 = t;
      } else {
        if (t < t0) return false;
        if (t < t1) t1 = t;
      }
    }
  }
  return true;
}

// The same test for four segments at once (lane kernels): the same IEEE operations per lane, so
// lane j is segment_hits_rect on lane j. A lane that fails one slab stays out (where the scalar
// test returns early).
//
// Lanes whose segment's bounding box is more than kSeparation away from the box are outside
// without the divisions: the scalar test rejects them too, since at such a gap the slab that
// separates them gives a parameter beyond [0, 1] by far more than rounding (the gap over a
// segment of length ≤ 100 is ≥ 1e-8 relative). When no lane is near, the test ends there.
inline simd::mask4 segment_hits_rect_lanes(simd::f64x4 x0, simd::f64x4 y0, simd::f64x4 x1,
                                           simd::f64x4 y1, const Box& b) {
  using V = simd::f64x4;
  constexpr double kSeparation = 1e-6;
  const simd::mask4 near =
      (simd::max(x0, x1) >= b.lo[0] - kSeparation) & (simd::min(x0, x1) <= b.hi[0] + kSeparation) &
      (simd::max(y0, y1) >= b.lo[1] - kSeparation) & (simd::min(y0, y1) <= b.hi[1] + kSeparation);
  if (!simd::any(near)) return simd::mask4{};
  const V dx = x1 - x0, dy = y1 - y0;
  const V p[4] = {-dx, dx, -dy, dy};
  const V q[4] = {x0 - b.lo[0], b.hi[0] - x0, y0 - b.lo[1], b.hi[1] - y0};
  V t0 = simd::broadcast(0.0), t1 = simd::broadcast(1.0);
  simd::mask4 inside = ~simd::mask4{};
  for (int i = 0; i < 4; ++i) {
    const simd::mask4 zero = p[i] == 0.0, neg = p[i] < 0.0, pos = ~zero & ~neg;
    inside &= ~(zero & (q[i] < 0.0));
    const V t = q[i] / p[i];
    inside &= ~(neg & (t > t1)) & ~(pos & (t < t0));
    t0 = simd::select(neg & (t > t0), t, t0);
    t1 = simd::select(pos & (t < t1), t, t1);
  }
  return inside;
}

inline bool segment_hits_any(double x0, double y0, double x1, double y1, const World& w) {
  for (const Box& b : w.boxes)
    if (segment_hits_rect(x0, y0, x1, y1, b)) return true;
  return false;
}

// Oriented rectangle (centre c, unit axis (ax, ay), half-length hl along it, half-width hw
// across) vs axis-aligned rectangle: separating-axis test on the four candidate axes.
inline bool oriented_rect_hits_rect(double cx, double cy, double ax, double ay, double hl,
                                    double hw, const Box& b) {
  const double bcx = 0.5 * (b.lo[0] + b.hi[0]), bcy = 0.5 * (b.lo[1] + b.hi[1]);
  const double bhx = 0.5 * (b.hi[0] - b.lo[0]), bhy = 0.5 * (b.hi[1] - b.lo[1]);
  const double dx = cx - bcx, dy = cy - bcy;
  // Perpendicular axis of the oriented rectangle.
  const double px = -ay, py = ax;
  // World x axis: projection radius of the oriented rectangle.
  if (std::fabs(dx) > bhx + hl * std::fabs(ax) + hw * std::fabs(px)) return false;
  if (std::fabs(dy) > bhy + hl * std::fabs(ay) + hw * std::fabs(py)) return false;
  // Oriented axes: projection radius of the axis-aligned box.
  if (std::fabs(dx * ax + dy * ay) > hl + bhx * std::fabs(ax) + bhy * std::fabs(ay)) return false;
  if (std::fabs(dx * px + dy * py) > hw + bhx * std::fabs(px) + bhy * std::fabs(py)) return false;
  return true;
}

// Closed axis-aligned boxes overlap (touching counts), 3-D.
inline bool boxes_overlap(const Box& a, const Box& b) {
  return a.lo[0] <= b.hi[0] && b.lo[0] <= a.hi[0] && a.lo[1] <= b.hi[1] && b.lo[1] <= a.hi[1] &&
         a.lo[2] <= b.hi[2] && b.lo[2] <= a.hi[2];
}

}  // namespace mpcmpnet
