#pragma once
// SVG pictures of worlds and plans: the workspace with obstacles and the robot drawn along the
// plan, plus a state-space panel. PNG output goes through rsvg-convert (librsvg2-bin).
#include <string>

#include "mpcmpnet/plan/plan.hpp"
#include "mpcmpnet/world/world.hpp"

namespace mpcmpnet {

struct RenderOptions {
  std::string title;           // drawn above the picture; empty = none
  bool state_panel = true;     // add the state-space panel next to the workspace
  int robot_poses = 12;        // robot drawn at about this many poses along the plan
  int pixels_per_panel = 480;  // nominal panel size
  bool tree = false;           // draw the plan's search tree (the plan must carry one)
};

// `plan` may be null (world only). Replays the plan's controls densely for the drawn path.
// With options.tree, also draws plan->tree (nodes and edges) under the path; fails when the
// plan has none.
std::string render_svg(const World& world, const Plan* plan, const RenderOptions& options = {});
// Writes .svg directly; any other extension (.png) is converted with rsvg-convert.
void render_to_file(const World& world, const Plan* plan, const std::string& out_path,
                    const RenderOptions& options = {});

}  // namespace mpcmpnet
