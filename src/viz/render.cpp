// SVG pictures of worlds and plans (viz/render.hpp).
//
// Layout: one or two workspace panels (equal aspect, the system's fixed workspace bounds) and,
// when a plan is given and options.state_panel is set, one state-space panel; then a legend
// and a caption. The plan is replayed densely from its start with the same propagation the
// planners use (propagate_visit), so the picture shows what the controls really do; if the
// replay becomes invalid, what was valid is drawn and the first invalid pose is marked red.
//
// Every shape is in pixel coordinates computed here (data y flipped so +y points up); numbers
// are written with two decimals at most.
#include "mpcmpnet/viz/render.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/core/io.hpp"
#include "mpcmpnet/core/math.hpp"
#include "mpcmpnet/propagate/propagate.hpp"
#include "mpcmpnet/systems/registry.hpp"
#include "svg.hpp"
#include "view3d.hpp"

namespace mpcmpnet {

namespace {

using namespace viz;

// ------------------------------------------------------------------------------------------
// Dense replay of a plan
// ------------------------------------------------------------------------------------------

template <class S>
struct Replay {
  using State = typename S::State;
  std::vector<State> states;  // states[0] = start, then one per valid step
  std::vector<double> times;
  std::vector<std::size_t> segment_ends;  // index of the state ending each complete segment
  State start{};
  std::optional<State> goal;
  double goal_radius = S::kGoalRadius;
  bool failed = false;           // the replay became invalid
  int failed_segment = -1;       // segment in which it did (-1: the start itself)
  std::optional<State> invalid;  // the first invalid state (one step past the last valid one)
  double total_time = 0;
};

template <class S>
typename S::State to_state(const std::vector<double>& v, const std::string& what) {
  if (static_cast<int>(v.size()) != S::kStateDim)
    fail("render", "plan " + what + " has " + std::to_string(v.size()) + " entries, expected " +
                       std::to_string(S::kStateDim) + " for " + S::kName);
  typename S::State x;
  for (int i = 0; i < S::kStateDim; ++i) x[i] = v[i];
  return x;
}

template <class S>
Replay<S> replay(const Plan& plan, const World& world) {
  Replay<S> r;
  r.start = to_state<S>(plan.start, "start");
  if (!plan.goal.empty()) r.goal = to_state<S>(plan.goal, "goal");
  if (plan.goal_radius > 0) r.goal_radius = plan.goal_radius;
  const double dt = plan.dt > 0 ? plan.dt : S::kDt;
  typename S::State x = r.start;
  r.states.push_back(x);
  r.times.push_back(0.0);
  if (!is_valid<S>(x, world)) {
    r.failed = true;
    r.invalid = x;
    return r;
  }
  long long total_steps = 0;
  for (std::size_t i = 0; i < plan.segments.size(); ++i) {
    const PlanSegment& seg = plan.segments[i];
    if (static_cast<int>(seg.control.size()) != S::kControlDim)
      fail("render", "plan segment " + std::to_string(i) + " has a control of " +
                         std::to_string(seg.control.size()) + " entries, expected " +
                         std::to_string(S::kControlDim));
    typename S::Control u;
    for (int k = 0; k < S::kControlDim; ++k) u[k] = seg.control[k];
    const long long steps = std::max(0LL, std::llround(seg.duration / dt));
    const int done = propagate_visit<S>(
        x, u, static_cast<int>(steps), world,
        [&](const typename S::State& s) {
          ++total_steps;
          r.states.push_back(s);
          r.times.push_back(static_cast<double>(total_steps) * dt);
        },
        dt);
    if (done < steps) {
      r.failed = true;
      r.failed_segment = static_cast<int>(i);
      typename S::State next = x;
      clip_control<S>(u);
      euler_step<S>(next, u, dt);
      r.invalid = next;
      break;
    }
    r.segment_ends.push_back(r.states.size() - 1);
  }
  r.total_time = static_cast<double>(total_steps) * dt;
  return r;
}

// Indices of about n states spread evenly over the replay (first and last included).
std::vector<std::size_t> pose_indices(std::size_t count, int n) {
  std::vector<std::size_t> idx;
  if (count == 0 || n <= 0) return idx;
  if (n == 1 || count == 1) return {count - 1};
  const std::size_t m = std::min<std::size_t>(static_cast<std::size_t>(n), count);
  for (std::size_t i = 0; i < m; ++i)
    idx.push_back(static_cast<std::size_t>(std::llround(
        static_cast<double>(i) * static_cast<double>(count - 1) / static_cast<double>(m - 1))));
  idx.erase(std::unique(idx.begin(), idx.end()), idx.end());
  return idx;
}

// ------------------------------------------------------------------------------------------
// Per-system drawing: obstacles, fixed scenery, the robot at one pose, the path point
// ------------------------------------------------------------------------------------------

// How a pose is drawn: colour, stroke width factor, dashed or not, and its class.
struct PoseStyle {
  std::string color;
  bool dashed = false;
  double width = 1.0;    // line width multiplier
  double opacity = 1.0;  // stroke opacity
  std::string cls;
};

std::string stroke(const PoseStyle& st, double w) {
  std::string s = "stroke=\"" + st.color + "\" stroke-width=\"" + num(w * st.width) +
                  "\" stroke-linecap=\"round\" stroke-linejoin=\"round\"";
  if (st.dashed) s += " stroke-dasharray=\"6 4\"";
  if (st.opacity < 1) s += " stroke-opacity=\"" + num(st.opacity) + "\"";
  return s;
}

void draw_obstacles(std::string& out, const Panel& p, const World& world, bool translucent) {
  const int a = p.dims[0], b = p.dims[1];
  const std::string style = std::string("fill=\"") + kObstacleFill + "\"" +
                            (translucent ? " fill-opacity=\"0.55\"" : "") + " stroke=\"" +
                            kObstacleStroke + "\" stroke-width=\"1\"";
  for (const Box& box : world.boxes)
    add(out, rect(p, box.lo[a], box.lo[b], box.hi[a], box.hi[b], style, "obstacle"));
}

// A workspace point as the panel shows it (its two coordinates dims).
P2 on_panel(const Panel& p, const drawing::Point& q) {
  return {q[p.dims[0]], q[p.dims[1]]};
}

template <class S>
P2 path_point(const typename S::State& x, const Panel& p) {
  return on_panel(p, S::path_point(x));
}

// The style of a filled mark: solid poses at `fill` × their opacity, dashed ones at
// `dashed_fill` or unfilled.
std::string fill_style(const drawing::PoseMark& m, const PoseStyle& st) {
  const bool none = st.dashed && m.dashed_fill < 0;
  return "fill=\"" + (none ? std::string("none") : st.color) + "\" fill-opacity=\"" +
         num(none        ? 0.0
             : st.dashed ? m.dashed_fill
                         : m.fill * st.opacity) +
         "\" ";
}

template <class S>
void draw_pose(std::string& out, const Panel& p, const typename S::State& x, const PoseStyle& st) {
  using drawing::MarkKind;
  for (const drawing::PoseMark& m : S::pose_marks(x)) {
    std::vector<P2> pts;
    for (const drawing::Point& q : m.pts) pts.push_back(on_panel(p, q));
    switch (m.kind) {
      case MarkKind::Polyline:
        add(out, polyline(p, pts, stroke(st, m.width), st.cls));
        break;
      case MarkKind::Line:
        add(out, line(p, pts[0][0], pts[0][1], pts[1][0], pts[1][1], stroke(st, m.width), st.cls));
        break;
      case MarkKind::Polygon:
        add(out, polygon(p, pts, fill_style(m, st) + stroke(st, m.width), st.cls));
        break;
      case MarkKind::Box:
        add(out, rect(p, pts[0][0], pts[0][1], pts[1][0], pts[1][1],
                      fill_style(m, st) + stroke(st, m.width), st.cls));
        break;
      case MarkKind::Dot:
        if (!st.dashed)
          add(out, dot(p, pts[0][0], pts[0][1], m.width * st.width, "fill=\"" + st.color + "\"",
                       st.cls));
        break;
    }
  }
}

// The system's scenery under everything (on_top = false) or over the robot (true).
template <class S>
void draw_scenery(std::string& out, const Panel& p, bool on_top) {
  using drawing::SceneryKind;
  for (const drawing::SceneryMark& m : S::scenery()) {
    if (m.on_top != on_top) continue;
    const P2 a = on_panel(p, m.pts[0]);
    const std::string dash =
        *m.dash ? std::string(" stroke-dasharray=\"") + m.dash + "\"" : std::string();
    const std::string stroked =
        std::string("stroke=\"") + m.color + "\" stroke-width=\"" + num(m.width) + "\"" + dash;
    switch (m.kind) {
      case SceneryKind::Line: {
        const P2 b = on_panel(p, m.pts[1]);
        add(out, line(p, a[0], a[1], b[0], b[1], stroked, m.cls));
        break;
      }
      case SceneryKind::Circle:
        add(out, data_circle(p, a[0], a[1], m.size, "fill=\"none\" " + stroked, m.cls));
        break;
      case SceneryKind::Mount: {
        const double x = p.X(a[0]), y = p.Y(a[1]);
        add(out, std::string("<path") + (*m.cls ? std::string(" class=\"") + m.cls + "\"" : "") +
                     " d=\"M" + num(x) + " " + num(y) + "L" + num(x - 8) + " " + num(y + 13) + "L" +
                     num(x + 8) + " " + num(y + 13) + "Z\" fill=\"" + m.color + "\"/>");
        break;
      }
      case SceneryKind::Pivot:
        add(out, dot(p, a[0], a[1], m.size, "fill=\"#ffffff\" " + stroked, m.cls));
        break;
    }
  }
}

// The robot in the 3-D view (systems with a 3-D workspace): its line marks.
template <class S>
std::vector<std::array<viz::P3, 2>> pose_lines_3d(const typename S::State& x) {
  std::vector<std::array<viz::P3, 2>> lines;
  for (const drawing::PoseMark& m : S::pose_marks(x)) {
    if (m.kind == drawing::MarkKind::Line) lines.push_back({m.pts[0], m.pts[1]});
    if (m.kind == drawing::MarkKind::Polyline)
      for (std::size_t i = 1; i < m.pts.size(); ++i) lines.push_back({m.pts[i - 1], m.pts[i]});
  }
  return lines;
}

// The goal region drawn in a panel is its true projection: the points (u, v) of the panel that
// some state of the region is drawn at. Each system gives, for a panel point, the state drawn
// there that is nearest to the goal under its metric (none if no state is drawn there); the
// point is in the region when that state is within the goal radius.

// Workspace panels: the states nearest to g whose path point (path_point) is (u, v); at most
// two (a fixed array: the scan asks at every pixel).
template <class S>
struct DrawnAt {
  std::array<typename S::State, 2> x{};
  int n = 0;
};

template <class S>
DrawnAt<S> drawn_at_workspace(const typename S::State& g, double u, double v, const Panel& p) {
  DrawnAt<S> at;
  at.n = S::states_at_path_point(g, u, v, p.dims, at.x);
  return at;
}

// The state panel (state_coords): the states drawn at (u, v), nearest to g; time is free.
template <class S>
typename S::State drawn_at_state_panel(const typename S::State& g, double u, double v) {
  typename S::State x = g;
  if (S::kDrawing.state_x.index >= 0) x[S::kDrawing.state_x.index] = u;
  x[S::kDrawing.state_y.index] = v;
  return x;
}

// Fills the panel points where `inside(u, v)` holds, scanned in columns of 2 px (one path).
template <class F>
std::string region_path(const Panel& p, F&& inside, const std::string& style,
                        const std::string& cls) {
  std::string d;
  const double col = 2.0;
  const int cols = std::max(1, static_cast<int>(std::ceil(p.pw / col)));
  const int rows = std::max(1, static_cast<int>(std::ceil(p.ph)));
  for (int c = 0; c < cols; ++c) {
    const double px0 = p.ox + c * col, w = std::min(col, p.ox + p.pw - px0);
    const double u = p.ax.lo + (c + 0.5) * col / p.pw * (p.ax.hi - p.ax.lo);
    int run = -1;
    for (int r = 0; r <= rows; ++r) {
      bool in = false;
      if (r < rows) {
        const double v = p.ay.hi - (r + 0.5) / p.ph * (p.ay.hi - p.ay.lo);
        in = inside(u, v);
      }
      if (in && run < 0) run = r;
      if (!in && run >= 0) {
        d += "M" + num(px0) + " " + num(p.oy + run) + "h" + num(w) + "v" + num(r - run) + "h" +
             num(-w) + "Z";
        run = -1;
      }
    }
  }
  if (d.empty()) return "";
  std::string out = "<path class=\"" + cls + "\" d=\"";
  out += d;
  out += "\" ";
  out += style;
  out += "/>";
  return out;
}

std::string goal_region_style() {
  return std::string("fill=\"") + kGoalColor + "\" fill-opacity=\"0.13\" stroke=\"none\"";
}

template <class S>
std::string goal_region_workspace(const Panel& p, const typename S::State& g, double radius) {
  return region_path(
      p,
      [&](double u, double v) {
        const DrawnAt<S> at = drawn_at_workspace<S>(g, u, v, p);
        for (int i = 0; i < at.n; ++i)
          if (S::distance(at.x[i], g) <= radius) return true;
        return false;
      },
      goal_region_style(), "goal-region");
}

template <class S>
std::string goal_region_state_panel(const Panel& p, const typename S::State& g, double radius) {
  return region_path(
      p,
      [&](double u, double v) {
        return S::distance(drawn_at_state_panel<S>(g, u, v), g) <= radius;
      },
      goal_region_style(), "goal-region");
}

// ------------------------------------------------------------------------------------------
// Per-system panel definitions
// ------------------------------------------------------------------------------------------

struct StatePanelSpec {
  Axis ax, ay;
  std::string title;
  std::array<bool, 2> angle{false, false};
  bool time_axis = false;  // ax is time
};

template <class S>
std::vector<Panel> workspace_panels() {
  std::vector<Panel> ps;
  auto make = [&](int a, int b, const std::string& la, const std::string& lb,
                  const std::string& title) {
    Panel p;
    p.dims = {a, b};
    p.ax = {S::kWorkspaceLo[a], S::kWorkspaceHi[a], la};
    p.ay = {S::kWorkspaceLo[b], S::kWorkspaceHi[b], lb};
    p.title = title;
    ps.push_back(p);
  };
  if constexpr (S::kWorkspaceDim == 3) {
    make(0, 1, "x", "y", "workspace, top view (x–y)");
    make(0, 2, "x", "z", "workspace, side view (x–z)");
  } else {
    make(0, 1, "x", "y", "workspace");
  }
  return ps;
}

// The system's state panel (drawing::Style); a time axis ends at t_end.
template <class S>
StatePanelSpec state_panel_spec(double t_end) {
  const auto axis = [&](const drawing::StateAxis& a) {
    if (a.index < 0) return Axis{0, t_end, a.label};
    return Axis{a.lo, a.hi, a.label, S::kIsAngle[a.index]};
  };
  const auto angle = [](const drawing::StateAxis& a) {
    return a.index >= 0 && S::kIsAngle[a.index];
  };
  const drawing::Style& d = S::kDrawing;
  return {axis(d.state_x),
          axis(d.state_y),
          d.state_title,
          {angle(d.state_x), angle(d.state_y)},
          d.state_x.index < 0};
}

template <class S>
P2 state_coords(const typename S::State& x, double t) {
  const drawing::Style& d = S::kDrawing;
  return {d.state_x.index < 0 ? t : x[d.state_x.index], x[d.state_y.index]};
}

// ------------------------------------------------------------------------------------------
// The search tree (render --tree)
// ------------------------------------------------------------------------------------------

// Each edge is replayed from its parent's state and drawn through about this many points per
// segment; trees larger than kMaxTreeNodesDrawn are drawn from the root up to that many nodes
// (creation order: the drawn part stays connected).
constexpr int kTreePointsPerSegment = 6;
constexpr std::size_t kMaxTreeNodesDrawn = 30000;
constexpr const char* kTreeColor = "#8fa3b8";

template <class S>
struct TreePoints {
  using State = typename S::State;
  std::vector<std::vector<std::pair<State, double>>> edges;  // (state, time from the start)
  std::vector<std::pair<State, double>> nodes;
  std::size_t total = 0;  // nodes in the tree
};

template <class S>
TreePoints<S> tree_points(const PlanTree& t, const World& world, double dt) {
  TreePoints<S> out;
  out.total = t.nodes.size();
  const std::size_t n = std::min(t.nodes.size(), kMaxTreeNodesDrawn);
  for (std::size_t i = 0; i < n; ++i) {
    const PlanTreeNode& node = t.nodes[i];
    out.nodes.emplace_back(to_state<S>(node.state, "tree node"), node.cost);
    if (node.parent < 0) continue;
    const PlanTreeNode& parent = t.nodes[static_cast<std::size_t>(node.parent)];
    typename S::State x = to_state<S>(parent.state, "tree node");
    double time = parent.cost;
    std::vector<std::pair<typename S::State, double>> pts{{x, time}};
    for (const PlanSegment& seg : node.edge) {
      typename S::Control u;
      for (int k = 0; k < S::kControlDim; ++k) u[k] = seg.control[k];
      const int steps = static_cast<int>(std::max(0LL, std::llround(seg.duration / dt)));
      const int stride = std::max(1, steps / kTreePointsPerSegment);
      int k = 0;
      propagate_visit<S>(
          x, u, steps, world,
          [&](const typename S::State& s) {
            ++k;
            if (k % stride == 0 && k < steps) pts.emplace_back(s, time + k * dt);
          },
          dt);
      x = to_state<S>(seg.state, "tree edge");
      time += steps * dt;
      pts.emplace_back(x, time);
    }
    out.edges.push_back(std::move(pts));
  }
  return out;
}

// The tree's edges as one path and its nodes as one path of dots, in panel coordinates given by
// coords(state, time).
template <class S, class Coords>
std::string tree_lines(const Panel& p, const TreePoints<S>& tp, Coords&& coords,
                       std::array<bool, 2> angle) {
  std::string edges, nodes;
  const auto put = [&p](std::string& d, char op, const P2& q) {
    d += op;
    d += num(p.X(q[0]), 1);
    d += ' ';
    d += num(p.Y(q[1]), 1);
  };
  std::vector<P2> pts;
  for (const auto& e : tp.edges) {
    pts.clear();
    for (const auto& [x, t] : e) pts.push_back(coords(x, t));
    for (const auto& piece : split_at_wraps(pts, angle)) {
      if (piece.size() < 2) continue;
      put(edges, 'M', piece[0]);
      for (std::size_t i = 1; i < piece.size(); ++i) put(edges, 'L', piece[i]);
    }
  }
  for (const auto& [x, t] : tp.nodes) {
    put(nodes, 'M', coords(x, t));
    nodes += "h0";
  }
  std::string out;
  if (!edges.empty()) {
    out += "<path class=\"tree-edges\" d=\"";
    out += edges;
    out += "\" fill=\"none\" stroke=\"";
    out += kTreeColor;
    out += "\" stroke-width=\"0.6\" stroke-opacity=\"0.8\"/>\n";
  }
  // Dots shrink as the tree grows so that a large tree stays readable.
  const double w = tp.nodes.size() > 5000 ? 1.6 : tp.nodes.size() > 500 ? 2.2 : 3.0;
  if (!nodes.empty()) {
    out += "<path class=\"tree-nodes\" d=\"";
    out += nodes;
    out += "\" stroke=\"";
    out += kTreeColor;
    out += "\" stroke-width=\"" + num(w) + "\" stroke-linecap=\"round\"/>\n";
  }
  return out;
}

// ------------------------------------------------------------------------------------------
// Legend
// ------------------------------------------------------------------------------------------

enum class Swatch {
  Obstacle,
  Start,
  Goal,
  Path,
  ShootingPath,
  SearchPath,
  Poses,
  SegmentEnd,
  Failure,
  GoalRegion,
  Tree
};

const char* stage_path_color(SegmentStage stage) {
  return stage == SegmentStage::kShooting ? kShootingPathColor
         : stage == SegmentStage::kSearch ? kSearchPathColor
                                          : kPathColor;
}

bool plan_has_stages(const Plan* plan) {
  if (!plan) return false;
  for (const PlanSegment& s : plan->segments)
    if (s.stage != SegmentStage::kUnknown) return true;
  return false;
}

struct LegendItem {
  Swatch swatch;
  std::string label;
};

// Draws the legend left to right from (x0, y0), wrapping at max_x; returns the height used.
double draw_legend(std::string& out, const std::vector<LegendItem>& items, double x0, double y0,
                   double max_x) {
  const double row_h = 20, sw = 22;
  double x = x0, y = y0;
  const std::string font = std::string(kFont) + " font-size=\"11\" fill=\"" + kTextColor + "\"";
  add(out, "<g class=\"legend\">");
  for (const LegendItem& it : items) {
    const double w = sw + 6 + 5.7 * static_cast<double>(it.label.size()) + 16;
    if (x + w > max_x && x > x0) {
      x = x0;
      y += row_h;
    }
    const double cy = y + row_h / 2;
    auto hl = [&](const std::string& style) {
      add(out, "<line x1=\"" + num(x) + "\" y1=\"" + num(cy) + "\" x2=\"" + num(x + sw) +
                   "\" y2=\"" + num(cy) + "\" " + style + "/>");
    };
    switch (it.swatch) {
      case Swatch::Obstacle:
        add(out, "<rect x=\"" + num(x + 4) + "\" y=\"" + num(cy - 7) +
                     "\" width=\"14\" height=\"14\" fill=\"" + kObstacleFill + "\" stroke=\"" +
                     kObstacleStroke + "\"/>");
        break;
      case Swatch::Start:
        hl(std::string("stroke=\"") + kStartColor +
           "\" stroke-width=\"3.5\" stroke-linecap=\"round\"");
        break;
      case Swatch::Goal:
        hl(std::string("stroke=\"") + kGoalColor +
           "\" stroke-width=\"2.5\" stroke-dasharray=\"6 4\"");
        break;
      case Swatch::GoalRegion:
        add(out, "<circle cx=\"" + num(x + sw / 2) + "\" cy=\"" + num(cy) + "\" r=\"7\" fill=\"" +
                     kGoalColor + "\" fill-opacity=\"0.13\"/>");
        break;
      case Swatch::Path:
        hl(std::string("stroke=\"") + kPathColor + "\" stroke-width=\"1.6\"");
        break;
      case Swatch::ShootingPath:
        hl(std::string("stroke=\"") + kShootingPathColor + "\" stroke-width=\"1.6\"");
        break;
      case Swatch::SearchPath:
        hl(std::string("stroke=\"") + kSearchPathColor + "\" stroke-width=\"1.6\"");
        break;
      case Swatch::Poses:
        for (int k = 0; k < 4; ++k)
          add(out, "<line x1=\"" + num(x + k * 6) + "\" y1=\"" + num(cy + 6) + "\" x2=\"" +
                       num(x + k * 6 + 3) + "\" y2=\"" + num(cy - 6) + "\" stroke=\"" +
                       fade_color(k / 3.0) + "\" stroke-width=\"3\" stroke-linecap=\"round\"/>");
        break;
      case Swatch::SegmentEnd:
        add(out, "<circle cx=\"" + num(x + sw / 2) + "\" cy=\"" + num(cy) +
                     "\" r=\"2.6\" fill=\"#ffffff\" stroke=\"#333333\" stroke-width=\"1.2\"/>");
        break;
      case Swatch::Tree:
        hl(std::string("stroke=\"") + kTreeColor + "\" stroke-width=\"1\"");
        add(out, "<circle cx=\"" + num(x + sw / 2) + "\" cy=\"" + num(cy) + "\" r=\"1.8\" fill=\"" +
                     kTreeColor + "\"/>");
        break;
      case Swatch::Failure: {
        const double cx = x + sw / 2, h = 5;
        add(out, "<path d=\"M" + num(cx - h) + " " + num(cy - h) + "L" + num(cx + h) + " " +
                     num(cy + h) + "M" + num(cx - h) + " " + num(cy + h) + "L" + num(cx + h) + " " +
                     num(cy - h) + "\" stroke=\"" + kFailColor +
                     "\" stroke-width=\"2.5\" fill=\"none\"/>");
        break;
      }
    }
    add(out, text(x + sw + 6, cy + 4, it.label, font));
    x += w;
  }
  add(out, "</g>");
  return y + row_h - y0;
}

// ------------------------------------------------------------------------------------------
// The picture
// ------------------------------------------------------------------------------------------

template <class S>
std::string render(const World& world, const Plan* plan, const RenderOptions& opt) {
  using State = typename S::State;
  const double P = std::max(160, opt.pixels_per_panel);

  std::optional<Replay<S>> rp;
  if (plan) rp = replay<S>(*plan, world);
  std::optional<TreePoints<S>> tree;
  if (opt.tree) {
    if (!plan || !plan->tree)
      fail("render", "--tree needs a plan that carries its search tree (plan --save-tree)");
    tree = tree_points<S>(*plan->tree, world, plan->dt > 0 ? plan->dt : S::kDt);
  }

  // ---- panels and layout ----
  std::vector<Panel> ws = workspace_panels<S>();
  for (Panel& p : ws) {
    // Equal aspect: one scale for both axes, the long side at most 1.6 P wide or P tall.
    const double dx = p.ax.hi - p.ax.lo, dy = p.ay.hi - p.ay.lo;
    const double s = std::min(1.6 * P / dx, P / dy);
    p.pw = dx * s;
    p.ph = dy * s;
  }
  const bool with_state = plan && opt.state_panel;
  // A workspace that is a wide strip stacks its panels; the others go side by side.
  const bool stacked =
      ws.size() == 1 && ws[0].ax.hi - ws[0].ax.lo >= 3 * (ws[0].ay.hi - ws[0].ay.lo);
  double t_end = 1.0;
  if (rp) t_end = std::max({rp->total_time, plan->cost, 1e-3});
  {
    // Time axes end on a tick at or after the end of the plan.
    const auto t = ticks(Axis{0, t_end, ""});
    if (t.size() >= 2) {
      const double step = t[1].first - t[0].first;
      t_end = std::ceil(t_end / step - 1e-9) * step;
    }
  }
  const StatePanelSpec spec = state_panel_spec<S>(t_end);
  Panel sp;
  if (with_state) {
    sp.ax = spec.ax;
    sp.ay = spec.ay;
    sp.title = spec.title;
    sp.grid = true;
    if (stacked) {
      sp.pw = ws[0].pw;
      sp.ph = 0.45 * P;
    } else if (S::kDrawing.state_equal_scales) {
      sp.pw = sp.ph = ws[0].ph;
    } else {
      sp.pw = P;
      sp.ph = ws[0].ph;
    }
  }
  std::vector<Panel*> all;
  for (Panel& p : ws) all.push_back(&p);
  if (with_state) all.push_back(&sp);

  const double pad = 12;
  const double title_h = opt.title.empty() ? 0 : 30;
  double x = pad, y = pad + title_h, width = 0, bottom = 0;
  for (std::size_t i = 0; i < all.size(); ++i) {
    Panel& p = *all[i];
    p.ox = x + kMarginL;
    p.oy = y + kMarginT;
    p.clip_id = "clip" + std::to_string(i);
    const double right = p.ox + p.pw + kMarginR, low = p.oy + p.ph + kMarginB;
    width = std::max(width, right);
    bottom = std::max(bottom, low);
    if (stacked)
      y = low;
    else
      x = right;
  }
  width += pad;
  // Systems with a 3-D workspace: a 3-D view below the row, the legend beside it.
  Panel p3;
  const bool with_3d = S::kWorkspaceDim == 3;
  if constexpr (S::kWorkspaceDim == 3) {
    viz::P3 lo, hi;
    for (int k = 0; k < 3; ++k) {
      lo[k] = S::kWorkspaceLo[k];
      hi[k] = S::kWorkspaceHi[k];
    }
    p3 = viz::view3d_panel(lo, hi, 1.6 * P);
    p3.title = "workspace, 3-D view (hidden path dashed)";
    p3.ox = pad + kMarginL;
    p3.oy = bottom + kMarginT;
    p3.clip_id = "clip3d";
    width = std::max(width, p3.ox + p3.pw + kMarginR + pad);
  }

  // ---- legend items ----
  std::vector<LegendItem> legend;
  if (!world.boxes.empty()) legend.push_back({Swatch::Obstacle, "obstacle"});
  if (rp) {
    legend.push_back({Swatch::Start, "start"});
    if (rp->goal) {
      legend.push_back({Swatch::Goal, "goal"});
      legend.push_back({Swatch::GoalRegion, "goal region"});
    }
    const std::string path_name = S::kDrawing.path_name;
    if (plan_has_stages(plan)) {
      bool used[kSegmentStages] = {};
      for (const PlanSegment& seg : plan->segments) used[static_cast<int>(seg.stage)] = true;
      if (used[static_cast<int>(SegmentStage::kCem)] || used[0])
        legend.push_back({Swatch::Path, path_name + ", stage 1: CEM towards targets"});
      if (used[static_cast<int>(SegmentStage::kShooting)])
        legend.push_back({Swatch::ShootingPath, "stage 2: random shooting"});
      if (used[static_cast<int>(SegmentStage::kSearch)])
        legend.push_back({Swatch::SearchPath, "stage 3: search"});
    } else {
      legend.push_back({Swatch::Path, path_name});
    }
    if (tree)
      legend.push_back(
          {Swatch::Tree, "search tree (" + std::to_string(tree->total) + " nodes" +
                             (tree->nodes.size() < tree->total
                                  ? ", the first " + std::to_string(tree->nodes.size()) + " drawn)"
                                  : ")")});
    if (opt.robot_poses > 0)
      legend.push_back({Swatch::Poses, "robot along the plan (light = early)"});
    if (!plan->segments.empty() && plan->segments.size() <= kMaxSegmentMarkers)
      legend.push_back({Swatch::SegmentEnd, "segment end"});
    if (rp->failed) legend.push_back({Swatch::Failure, "replay invalid here"});
  }

  std::string body;

  // ---- workspace panels ----
  for (const Panel& p : ws) {
    begin_panel(body, p);
    draw_scenery<S>(body, p, false);
    if (rp) {
      const Replay<S>& r = *rp;
      // goal region, under the obstacles so they stay grey
      if (r.goal) add(body, goal_region_workspace<S>(p, *r.goal, r.goal_radius));
      if (tree)
        body += tree_lines<S>(
            p, *tree, [&p](const State& x, double) { return path_point<S>(x, p); }, {false, false});
    }
    draw_obstacles(body, p, world, S::kWorkspaceDim == 3);
    if (rp) {
      const Replay<S>& r = *rp;
      // path
      // path: one colour, or per run of segments made in the same stage
      const auto style = [](const char* color) {
        return std::string("stroke=\"") + color +
               "\" stroke-width=\"1.6\" stroke-linejoin=\"round\"";
      };
      const auto draw_states = [&](std::size_t from, std::size_t to, const char* color) {
        std::vector<P2> pts;
        pts.reserve(to - from + 1);
        for (std::size_t i = from; i <= to && i < r.states.size(); ++i)
          pts.push_back(path_point<S>(r.states[i], p));
        body += path_lines(p, pts, {false, false}, style(color));
      };
      if (!plan_has_stages(plan)) {
        draw_states(0, r.states.size() - 1, kPathColor);
      } else {
        std::size_t from = 0, i = 0;
        while (i < r.segment_ends.size()) {
          const SegmentStage stage = plan->segments[i].stage;
          std::size_t j = i;
          while (j + 1 < r.segment_ends.size() && plan->segments[j + 1].stage == stage) ++j;
          draw_states(from, r.segment_ends[j], stage_path_color(stage));
          from = r.segment_ends[j];
          i = j + 1;
        }
        if (from + 1 < r.states.size()) draw_states(from, r.states.size() - 1, kPathColor);
      }
      // poses, light (early) to dark (late)
      const auto idx = pose_indices(r.states.size(), opt.robot_poses);
      for (std::size_t k = 0; k < idx.size(); ++k) {
        const double f =
            idx.size() == 1 ? 1.0 : static_cast<double>(k) / static_cast<double>(idx.size() - 1);
        draw_pose<S>(body, p, r.states[idx[k]], {fade_color(f), false, 1.0, 0.9, "pose"});
      }
      // segment ends
      const bool markers = r.segment_ends.size() <= kMaxSegmentMarkers;
      for (std::size_t e : r.segment_ends) {
        if (!markers) break;
        const P2 q = path_point<S>(r.states[e], p);
        add(body, dot(p, q[0], q[1], 2.6,
                      "fill=\"#ffffff\" stroke=\"#333333\" stroke-width=\"1.2\"", "segment-end"));
      }
      if (r.goal) draw_pose<S>(body, p, *r.goal, {kGoalColor, true, 0.8, 1.0, "goal"});
      draw_pose<S>(body, p, r.start, {kStartColor, false, 1.0, 1.0, "start"});
      if (r.failed && r.invalid) {
        draw_pose<S>(body, p, *r.invalid, {kFailColor, false, 1.0, 0.8, "failure"});
        const P2 q = path_point<S>(*r.invalid, p);
        add(body, fail_marker(p, q[0], q[1]));
      }
    }
    draw_scenery<S>(body, p, true);
    end_clip(body);
    end_panel(body, p);
  }

  // ---- state panel ----
  if (with_state) {
    const Replay<S>& r = *rp;
    const Panel& p = sp;
    begin_panel(body, p);
    if (r.goal) add(body, goal_region_state_panel<S>(p, *r.goal, r.goal_radius));
    if (tree)
      body += tree_lines<S>(
          p, *tree, [](const State& x, double t) { return state_coords<S>(x, t); }, spec.angle);
    std::vector<P2> pts;
    pts.reserve(r.states.size());
    for (std::size_t i = 0; i < r.states.size(); ++i)
      pts.push_back(state_coords<S>(r.states[i], r.times[i]));
    body += path_lines(
        p, pts, spec.angle,
        std::string("stroke=\"") + "#2b5c8a" + "\" stroke-width=\"1.6\" stroke-linejoin=\"round\"");
    end_clip(body);  // markers below sit on the panel's edges (t = 0, θ = ±π) and stay whole
    for (std::size_t e : r.segment_ends) {
      if (r.segment_ends.size() > kMaxSegmentMarkers) break;
      const P2 q = state_coords<S>(r.states[e], r.times[e]);
      add(body, dot(p, q[0], q[1], 2.6, "fill=\"#ffffff\" stroke=\"#333333\" stroke-width=\"1.2\"",
                    "segment-end"));
    }
    if (r.goal) {
      const P2 g = state_coords<S>(*r.goal, t_end);
      const std::string gs = std::string("stroke=\"") + kGoalColor +
                             "\" stroke-width=\"1.8\" stroke-dasharray=\"6 4\"";
      if (spec.time_axis)
        add(body, line(p, p.ax.lo, g[1], p.ax.hi, g[1], gs, "goal"));
      else
        add(body, dot(p, g[0], g[1], 6, "fill=\"none\" " + gs, "goal"));
    }
    const P2 s0 = state_coords<S>(r.start, 0.0);
    add(body, dot(p, s0[0], s0[1], 4.5, std::string("fill=\"") + kStartColor + "\"", "start"));
    if (r.failed && r.invalid) {
      const double dt = plan->dt > 0 ? plan->dt : S::kDt;
      const P2 q = state_coords<S>(*r.invalid, r.times.back() + (r.failed_segment >= 0 ? dt : 0.0));
      add(body, fail_marker(p, q[0], q[1]));
    }
    end_panel(body, p);
  }

  // ---- 3-D view ----
  double yy = bottom + 2;
  if constexpr (S::kWorkspaceDim == 3) {
    viz::View3dScene sc;
    for (int k = 0; k < 3; ++k) {
      sc.lo[k] = S::kWorkspaceLo[k];
      sc.hi[k] = S::kWorkspaceHi[k];
    }
    const auto pos = [](const State& x) { return viz::P3{x[0], x[1], x[2]}; };
    if (rp) {
      const Replay<S>& r = *rp;
      // Each state's colour: the stage of the segment whose step ends there.
      std::vector<const char*> color(r.states.size(), kPathColor);
      if (plan_has_stages(plan)) {
        std::size_t from = 1;
        for (std::size_t k = 0; k < r.segment_ends.size(); ++k) {
          for (std::size_t i = from; i <= r.segment_ends[k]; ++i)
            color[i] = stage_path_color(plan->segments[k].stage);
          from = r.segment_ends[k] + 1;
        }
      }
      const std::size_t stride = std::max<std::size_t>(1, r.states.size() / 1500);
      for (std::size_t i = 0; i < r.states.size(); i += stride) {
        sc.path.push_back(pos(r.states[i]));
        sc.path_color.emplace_back(color[i]);
      }
      if (!r.states.empty() && (r.states.size() - 1) % stride != 0) {
        sc.path.push_back(pos(r.states.back()));
        sc.path_color.emplace_back(color.back());
      }
      const auto idx = pose_indices(r.states.size(), opt.robot_poses);
      for (std::size_t k = 0; k < idx.size(); ++k) {
        const double f =
            idx.size() == 1 ? 1.0 : static_cast<double>(k) / static_cast<double>(idx.size() - 1);
        sc.poses.push_back(
            {pose_lines_3d<S>(r.states[idx[k]]), pos(r.states[idx[k]]), fade_color(f), false, 0.9});
      }
      if (r.goal) {
        sc.goal = pos(*r.goal);
        sc.goal_radius = r.goal_radius;
        sc.poses.push_back({pose_lines_3d<S>(*r.goal), pos(*r.goal), kGoalColor, true, 0.8});
      }
      sc.start = pos(r.start);
      sc.poses.push_back({pose_lines_3d<S>(r.start), pos(r.start), kStartColor, false, 1.0});
      if (r.failed && r.invalid) sc.failure = pos(*r.invalid);
    }
    begin_panel(body, p3);
    viz::draw_view3d(body, p3, world, sc);
    end_clip(body);
    end_panel(body, p3);
  }

  // ---- legend and caption ----
  if (with_3d) {
    // Beside the 3-D view when there is room, else below it.
    const double lx = p3.ox + p3.pw + kMarginR + 8;
    const double ly = p3.oy;
    double legend_bottom = ly;
    if (!legend.empty() && width - pad - lx > 200)
      legend_bottom = ly + draw_legend(body, legend, lx, ly, width - pad);
    else if (!legend.empty())
      legend_bottom = p3.oy + p3.ph + kMarginB +
                      draw_legend(body, legend, pad + 8, p3.oy + p3.ph + kMarginB, width - pad);
    yy = std::max(p3.oy + p3.ph + kMarginB / 2, legend_bottom) + 4;
  } else if (!legend.empty()) {
    yy += draw_legend(body, legend, pad + 8, yy, width - pad) + 4;
  }
  std::string caption = std::string("system: ") + S::kName;
  if (world.id >= 0)
    caption += "  ·  world " + std::to_string(world.id) +
               (world.split.empty() ? "" : " (" + world.split + ")");
  caption += "  ·  " + std::to_string(world.boxes.size()) + " obstacles";
  if (plan) {
    caption += "  ·  cost " + num(plan->cost, 3) + " s  ·  " +
               std::to_string(plan->segments.size()) +
               (plan->segments.size() == 1 ? " segment" : " segments");
    if (!plan->stats.planner.empty()) caption += "  ·  " + plan->stats.planner;
    caption += plan->solved ? "  ·  solved" : "  ·  not solved";
    if (rp->failed)
      caption += rp->failed_segment < 0
                     ? "  ·  start state invalid"
                     : "  ·  replay invalid in segment " + std::to_string(rp->failed_segment);
  }
  add(body, text(pad + 8, yy + 14, caption,
                 std::string(kFont) + " font-size=\"11\" fill=\"#555555\" class=\"caption\""));
  yy += 22;
  const double height = yy + pad;

  return svg_document(width, height, body, opt.title, pad + 8, pad + 20, 16);
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'')
      q += "'\\''";
    else
      q += c;
  }
  return q + "'";
}

std::string lower_extension(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

}  // namespace

std::string render_svg(const World& world, const Plan* plan, const RenderOptions& options) {
  if (plan && !plan->system.empty() && plan->system != world.system)
    fail("render",
         "plan is for system '" + plan->system + "' but the world is for '" + world.system + "'");
  return visit_system(world.system, [&](auto s) {
    using S = decltype(s);
    return render<S>(world, plan, options);
  });
}

void render_to_file(const World& world, const Plan* plan, const std::string& out_path,
                    const RenderOptions& options) {
  namespace fs = std::filesystem;
  const std::string svg = render_svg(world, plan, options);
  const std::string ext = lower_extension(out_path);
  if (ext == ".svg") {
    write_file_atomic(out_path, svg);
    return;
  }
  std::string format;
  if (ext == ".png")
    format = "png";
  else if (ext == ".pdf")
    format = "pdf";
  else if (ext == ".ps")
    format = "ps";
  else if (ext == ".eps")
    format = "eps";
  else
    fail(out_path, "unsupported picture format '" + ext + "' (use .svg, .png, .pdf, .ps or .eps)");

  static std::atomic<unsigned> counter{0};
  const std::string stem =
      "mpcmpnet-render-" + std::to_string(::getpid()) + "-" + std::to_string(counter.fetch_add(1));
  std::error_code ec;
  fs::path tmpdir = fs::temp_directory_path(ec);
  if (ec) tmpdir = "/tmp";
  const std::string tmp_svg = (tmpdir / (stem + ".svg")).string();
  const std::string tmp_err = (tmpdir / (stem + ".err")).string();
  write_file_atomic(tmp_svg, svg);

  const fs::path target(out_path);
  if (target.has_parent_path()) fs::create_directories(target.parent_path(), ec);
  // Convert into a temporary file beside the target, then rename: never a partial picture.
  const std::string tmp_out = out_path + ".tmp." + std::to_string(::getpid());
  const std::string cmd = "rsvg-convert -f " + format + " -o " + shell_quote(tmp_out) + " " +
                          shell_quote(tmp_svg) + " 2> " + shell_quote(tmp_err);
  const int status = std::system(cmd.c_str());
  std::string err;
  {
    std::FILE* f = std::fopen(tmp_err.c_str(), "rb");
    if (f) {
      char buf[512];
      const std::size_t n = std::fread(buf, 1, sizeof buf - 1, f);
      err.assign(buf, n);
      std::fclose(f);
    }
    while (!err.empty() && (err.back() == '\n' || err.back() == '\r')) err.pop_back();
  }
  std::remove(tmp_svg.c_str());
  std::remove(tmp_err.c_str());
  if (status == -1) {
    std::remove(tmp_out.c_str());
    fail(out_path, "could not run rsvg-convert (cannot start a shell)");
  }
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (code == 127) {
    std::remove(tmp_out.c_str());
    fail(out_path, "rsvg-convert not found: install librsvg2-bin, or write .svg instead");
  }
  if (code != 0) {
    std::remove(tmp_out.c_str());
    fail(out_path, "rsvg-convert failed (exit status " + std::to_string(code) + ")" +
                       (err.empty() ? std::string() : ": " + err));
  }
  if (std::rename(tmp_out.c_str(), out_path.c_str()) != 0) {
    std::remove(tmp_out.c_str());
    fail(out_path, "cannot write the picture (rename failed)");
  }
}

}  // namespace mpcmpnet
