#pragma once
// The vocabulary a system's file uses to say how it is drawn (viz/render.hpp draws it): the
// robot at a pose and the fixed scenery as marks in workspace coordinates, the point its path is
// drawn through, and which of its components the state-space panel shows. Plain geometry and
// colours: no picture format here.
#include <array>
#include <utility>
#include <vector>

namespace mpcmpnet::drawing {

// A point of the workspace (x, y, z; z = 0 for a planar system). A panel shows two of them.
using Point = std::array<double, 3>;

enum class MarkKind {
  Polyline,  // through pts
  Line,      // pts[0] to pts[1]
  Polygon,   // closed through pts
  Box,       // the axis-aligned box with corners pts[0] and pts[1]
  Dot,       // a dot at pts[0], radius `width` pixels; not drawn for a dashed pose (the goal)
};

// One mark of the robot at a pose, in the pose's colour. `width` scales the stroke (a dot's
// radius), in pixels times the pose's width. Filled shapes: `fill` is the fill opacity for a
// solid pose (times the pose's opacity), `dashed_fill` for a dashed one (< 0: no fill).
struct PoseMark {
  MarkKind kind = MarkKind::Line;
  std::vector<Point> pts;
  double width = 1.0;
  double fill = 0.0;
  double dashed_fill = -1.0;
};

enum class SceneryKind {
  Line,    // pts[0] to pts[1]
  Circle,  // centre pts[0], radius `size` in data units
  Mount,   // a small filled triangle hanging under pts[0] (a fixed base)
  Pivot,   // a small open dot at pts[0], radius `size` pixels (a joint on top of the robot)
};

// Fixed scenery: drawn under everything else, or on top of the robot when `on_top`.
struct SceneryMark {
  SceneryKind kind = SceneryKind::Line;
  std::vector<Point> pts;
  const char* color = "#555555";
  double width = 1.0;     // stroke width in pixels
  const char* dash = "";  // stroke-dasharray, "" = solid
  double size = 0.0;      // Circle: radius in data units; Pivot: radius in pixels
  const char* cls = "";   // the element's class in the picture ("" = none)
  bool on_top = false;
};

// One axis of the state-space panel: state component `index` (−1: time from the start, in
// seconds) over [lo, hi] (a time axis ends where the plan does).
struct StateAxis {
  int index = -1;
  double lo = 0, hi = 1;
  const char* label = "";
};

// A planar vehicle's rectangular body from its corners, counter-clockwise from front-left: the
// body filled, its front edge (corners 0 and 3) heavier.
inline std::vector<PoseMark> vehicle_body(const std::array<std::array<double, 2>, 4>& c) {
  std::vector<Point> body;
  for (const auto& q : c) body.push_back({q[0], q[1], 0});
  return {{MarkKind::Polygon, std::move(body), 1.2, 0.3, 0.08},
          {MarkKind::Line, {{c[0][0], c[0][1], 0}, {c[3][0], c[3][1], 0}}, 2.4}};
}

// How a system is drawn besides its poses and scenery.
struct Style {
  const char* path_name = "path";   // the legend's name for the path drawn
  StateAxis state_x, state_y;       // the state-space panel's axes
  const char* state_title = "";     // its title
  bool state_equal_scales = false;  // the state panel as tall as wide (two angles)
};

}  // namespace mpcmpnet::drawing
