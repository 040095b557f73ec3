#pragma once
// A 3-D view of a workspace box, its obstacles and a path (render.cpp, for systems with a 3-D
// workspace): an orthographic view from above and to the side with depth cues: a floor grid
// with the path's shadow, drop lines from start and goal to the floor, obstacles drawn back to
// front with their three visible faces shaded by orientation and lightened with distance, and
// the path drawn solid where it is in front and dashed where an obstacle hides it.
// Internal to src/viz.
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "mpcmpnet/world/world.hpp"
#include "svg.hpp"

namespace mpcmpnet::viz {

using P3 = std::array<double, 3>;

struct View3dScene {
  P3 lo{}, hi{};                        // the workspace box
  std::vector<P3> path;                 // dense positions along the plan
  std::vector<std::string> path_color;  // per point: the colour of the step ending there
  struct Pose {
    std::vector<std::array<P3, 2>> lines;  // the robot's shape as 3-D line segments
    P3 at{};                               // its reference point (occlusion test)
    std::string color;
    bool dashed = false;
    double width = 1.0;
  };
  std::vector<Pose> poses;  // drawn in order (the start and goal poses last)
  std::optional<P3> start, goal;
  double goal_radius = 0;     // a ball around the goal position; 0 = none
  std::optional<P3> failure;  // where a replay became invalid
};

// The panel (data coordinates = screen coordinates of the view, equal aspect) of about
// `height_px` pixels for the workspace box.
Panel view3d_panel(const P3& lo, const P3& hi, double height_px);

// Draws the scene into `p` (between begin_panel and end_clip).
void draw_view3d(std::string& out, const Panel& p, const World& world, const View3dScene& scene);

}  // namespace mpcmpnet::viz
