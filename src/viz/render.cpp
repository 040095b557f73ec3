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

namespace mpcmpnet {

namespace {

// ------------------------------------------------------------------------------------------
// Small SVG helpers
// ------------------------------------------------------------------------------------------

using P2 = std::array<double, 2>;

// Fixed-point with at most `decimals` decimals, trailing zeros trimmed ("12.5", "3", "-0.25").
std::string num(double v, int decimals = 2) {
  if (!std::isfinite(v)) return "0";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  std::string s = buf;
  if (s.find('.') != std::string::npos) {
    while (s.back() == '0') s.pop_back();
    if (s.back() == '.') s.pop_back();
  }
  if (s == "-0") s = "0";
  return s;
}

std::string escape_xml(const std::string& s) {
  std::string o;
  o.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&':
        o += "&amp;";
        break;
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '"':
        o += "&quot;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

// Palette (colour-blind-friendly enough, prints well in grey).
constexpr const char* kObstacleFill = "#9e9e9e";
constexpr const char* kObstacleStroke = "#616161";
constexpr const char* kStartColor = "#1a9641";
constexpr const char* kGoalColor = "#d7191c";
constexpr const char* kPathColor = "#f28e2b";
// A plan whose segments say which stage made them (plan.hpp, SegmentStage): the path drawn
// per stage, CEM towards learned targets in the path colour.
constexpr const char* kShootingPathColor = "#b07aa1";
constexpr const char* kSearchPathColor = "#9c755f";
// More segment ends than this hide the path under their markers: none are drawn.
constexpr std::size_t kMaxSegmentMarkers = 40;
constexpr const char* kFailColor = "#d7191c";
constexpr const char* kFrameColor = "#333333";
constexpr const char* kGridColor = "#e6e6e6";
constexpr const char* kTextColor = "#222222";

// Robot poses fade from light (early) to dark (late) blue.
std::string fade_color(double f) {
  f = clip(f, 0.0, 1.0);
  const int lo[3] = {189, 215, 238}, hi[3] = {8, 48, 107};
  char buf[16];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x",
                static_cast<int>(std::lround(lo[0] + f * (hi[0] - lo[0]))),
                static_cast<int>(std::lround(lo[1] + f * (hi[1] - lo[1]))),
                static_cast<int>(std::lround(lo[2] + f * (hi[2] - lo[2]))));
  return buf;
}

struct Axis {
  double lo = 0, hi = 1;
  std::string label;
  bool angle = false;  // ticks at multiples of π/2
};

// A plot area in pixels with its data ranges. `dims` says which workspace coordinates a
// workspace panel shows (x–y, or x–z for the quadrotor side view).
struct Panel {
  double ox = 0, oy = 0, pw = 0, ph = 0;
  Axis ax, ay;
  std::string title;
  std::array<int, 2> dims{0, 1};
  std::string clip_id;
  bool grid = false;

  double X(double x) const { return ox + (x - ax.lo) / (ax.hi - ax.lo) * pw; }
  double Y(double y) const { return oy + (ay.hi - y) / (ay.hi - ay.lo) * ph; }  // +y up
  double S() const { return pw / (ax.hi - ax.lo); }                             // pixels per x unit
  std::string xy(double x, double y) const { return num(X(x)) + "," + num(Y(y)); }
};

// Margins around each plot area (tick labels, axis labels, panel title).
constexpr double kMarginL = 58, kMarginR = 16, kMarginT = 26, kMarginB = 42;

void add(std::string& out, const std::string& s) {
  out += s;
  out += '\n';
}

std::string line(const Panel& p, double x1, double y1, double x2, double y2,
                 const std::string& style, const std::string& cls = "") {
  return "<line" + (cls.empty() ? std::string() : " class=\"" + cls + "\"") + " x1=\"" +
         num(p.X(x1)) + "\" y1=\"" + num(p.Y(y1)) + "\" x2=\"" + num(p.X(x2)) + "\" y2=\"" +
         num(p.Y(y2)) + "\" " + style + "/>";
}

std::string points_attr(const Panel& p, const std::vector<P2>& pts) {
  std::string s;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (i) s += ' ';
    s += p.xy(pts[i][0], pts[i][1]);
  }
  return s;
}

std::string polyline(const Panel& p, const std::vector<P2>& pts, const std::string& style,
                     const std::string& cls = "") {
  return "<polyline" + (cls.empty() ? std::string() : " class=\"" + cls + "\"") + " points=\"" +
         points_attr(p, pts) + "\" fill=\"none\" " + style + "/>";
}

std::string polygon(const Panel& p, const std::vector<P2>& pts, const std::string& style,
                    const std::string& cls = "") {
  return "<polygon" + (cls.empty() ? std::string() : " class=\"" + cls + "\"") + " points=\"" +
         points_attr(p, pts) + "\" " + style + "/>";
}

// Axis-aligned rectangle given by data corners.
std::string rect(const Panel& p, double x0, double y0, double x1, double y1,
                 const std::string& style, const std::string& cls = "") {
  const double px0 = p.X(std::min(x0, x1)), px1 = p.X(std::max(x0, x1));
  const double py0 = p.Y(std::max(y0, y1)), py1 = p.Y(std::min(y0, y1));
  return "<rect" + (cls.empty() ? std::string() : " class=\"" + cls + "\"") + " x=\"" + num(px0) +
         "\" y=\"" + num(py0) + "\" width=\"" + num(px1 - px0) + "\" height=\"" + num(py1 - py0) +
         "\" " + style + "/>";
}

// Circle at a data point with a radius in pixels.
std::string dot(const Panel& p, double x, double y, double r_px, const std::string& style,
                const std::string& cls = "") {
  return "<circle" + (cls.empty() ? std::string() : " class=\"" + cls + "\"") + " cx=\"" +
         num(p.X(x)) + "\" cy=\"" + num(p.Y(y)) + "\" r=\"" + num(r_px) + "\" " + style + "/>";
}

// Circle at a data point with a radius in data units (equal-aspect panels only).
std::string data_circle(const Panel& p, double x, double y, double r, const std::string& style,
                        const std::string& cls = "") {
  return dot(p, x, y, r * p.S(), style, cls);
}

// A red "x" marking where a replay became invalid.
std::string fail_marker(const Panel& p, double x, double y) {
  const double cx = p.X(x), cy = p.Y(y), h = 6;
  return "<path class=\"failure\" d=\"M" + num(cx - h) + " " + num(cy - h) + "L" + num(cx + h) +
         " " + num(cy + h) + "M" + num(cx - h) + " " + num(cy + h) + "L" + num(cx + h) + " " +
         num(cy - h) + "\" stroke=\"" + kFailColor + "\" stroke-width=\"2.5\" fill=\"none\"/>";
}

std::string text(double x, double y, const std::string& s, const std::string& attrs) {
  return "<text x=\"" + num(x) + "\" y=\"" + num(y) + "\" " + attrs + ">" + escape_xml(s) +
         "</text>";
}

// "Nice" ticks: steps of 1, 2, 2.5 or 5 × 10^k, about five per axis; multiples of π/2 for angles.
std::vector<std::pair<double, std::string>> ticks(const Axis& a) {
  std::vector<std::pair<double, std::string>> t;
  const double eps = 1e-9 * (a.hi - a.lo);
  if (a.angle) {
    const std::pair<double, const char*> cand[] = {
        {-kPi, "−π"}, {-kPi / 2, "−π/2"}, {0.0, "0"}, {kPi / 2, "π/2"}, {kPi, "π"}};
    for (const auto& [v, s] : cand)
      if (v >= a.lo - eps && v <= a.hi + eps) t.emplace_back(v, s);
    return t;
  }
  const double raw = (a.hi - a.lo) / 5.0;
  if (!(raw > 0)) return t;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  const double step = (f < 1.5 ? 1.0 : f < 2.25 ? 2.0 : f < 3.5 ? 2.5 : f < 7.5 ? 5.0 : 10.0) * mag;
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)) +
                                       (std::fabs(step / mag - 2.5) < 1e-9 ? 1 : 0));
  for (double k = std::ceil((a.lo - eps) / step); k * step <= a.hi + eps; k += 1.0) {
    const double v = k * step;
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, std::fabs(v) < eps ? 0.0 : v);
    t.emplace_back(v, buf);
  }
  return t;
}

constexpr const char* kFont = "font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\"";

// Frame, ticks, tick labels, axis labels, title, clip path; opens the clipped group.
void begin_panel(std::string& out, const Panel& p) {
  add(out, "<g class=\"panel\">");
  add(out, "<clipPath id=\"" + p.clip_id + "\"><rect x=\"" + num(p.ox) + "\" y=\"" + num(p.oy) +
               "\" width=\"" + num(p.pw) + "\" height=\"" + num(p.ph) + "\"/></clipPath>");
  add(out, "<rect x=\"" + num(p.ox) + "\" y=\"" + num(p.oy) + "\" width=\"" + num(p.pw) +
               "\" height=\"" + num(p.ph) + "\" fill=\"#ffffff\"/>");
  const auto xt = ticks(p.ax), yt = ticks(p.ay);
  if (p.grid) {
    for (const auto& [v, s] : xt)
      add(out, "<line x1=\"" + num(p.X(v)) + "\" y1=\"" + num(p.oy) + "\" x2=\"" + num(p.X(v)) +
                   "\" y2=\"" + num(p.oy + p.ph) + "\" stroke=\"" + kGridColor +
                   "\" stroke-width=\"1\"/>");
    for (const auto& [v, s] : yt)
      add(out, "<line x1=\"" + num(p.ox) + "\" y1=\"" + num(p.Y(v)) + "\" x2=\"" +
                   num(p.ox + p.pw) + "\" y2=\"" + num(p.Y(v)) + "\" stroke=\"" + kGridColor +
                   "\" stroke-width=\"1\"/>");
  }
  const std::string tick_style = std::string("stroke=\"") + kFrameColor + "\" stroke-width=\"1\"";
  const std::string label_style =
      std::string(kFont) + " font-size=\"11\" fill=\"" + kTextColor + "\"";
  for (const auto& [v, s] : xt) {
    const double x = p.X(v), y = p.oy + p.ph;
    add(out, "<line x1=\"" + num(x) + "\" y1=\"" + num(y) + "\" x2=\"" + num(x) + "\" y2=\"" +
                 num(y + 4) + "\" " + tick_style + "/>");
    add(out, text(x, y + 16, s, label_style + " text-anchor=\"middle\""));
  }
  for (const auto& [v, s] : yt) {
    const double x = p.ox, y = p.Y(v);
    add(out, "<line x1=\"" + num(x - 4) + "\" y1=\"" + num(y) + "\" x2=\"" + num(x) + "\" y2=\"" +
                 num(y) + "\" " + tick_style + "/>");
    add(out, text(x - 7, y + 4, s, label_style + " text-anchor=\"end\""));
  }
  const std::string axis_style =
      std::string(kFont) + " font-size=\"12\" fill=\"" + kTextColor + "\"";
  add(out,
      text(p.ox + p.pw / 2, p.oy + p.ph + 34, p.ax.label, axis_style + " text-anchor=\"middle\""));
  const double ylx = p.ox - 44, yly = p.oy + p.ph / 2;
  add(out, "<text x=\"" + num(ylx) + "\" y=\"" + num(yly) + "\" " + axis_style +
               " text-anchor=\"middle\" transform=\"rotate(-90 " + num(ylx) + " " + num(yly) +
               ")\">" + escape_xml(p.ay.label) + "</text>");
  if (!p.title.empty())
    add(out, text(p.ox, p.oy - 9, p.title,
                  std::string(kFont) + " font-size=\"13\" font-weight=\"bold\" fill=\"" +
                      kTextColor + "\""));
  add(out, "<g clip-path=\"url(#" + p.clip_id + ")\">");
}

// Closes the clipped group; what is drawn after it (markers) may overhang the frame.
void end_clip(std::string& out) {
  add(out, "</g>");
}

// Draws the frame over everything and closes the panel.
void end_panel(std::string& out, const Panel& p) {
  add(out, "<rect x=\"" + num(p.ox) + "\" y=\"" + num(p.oy) + "\" width=\"" + num(p.pw) +
               "\" height=\"" + num(p.ph) + "\" fill=\"none\" stroke=\"" + kFrameColor +
               "\" stroke-width=\"1.2\"/>");
  add(out, "</g>");
}

// Splits a 2-D polyline where an angle coordinate wraps (a jump of more than π), ending the
// piece on the border and starting the next one on the opposite border.
std::vector<std::vector<P2>> split_at_wraps(const std::vector<P2>& pts, std::array<bool, 2> angle) {
  std::vector<std::vector<P2>> pieces;
  if (pts.empty()) return pieces;
  std::vector<P2> cur{pts[0]};
  for (std::size_t i = 1; i < pts.size(); ++i) {
    const P2& a = pts[i - 1];
    const P2& b = pts[i];
    P2 d{b[0] - a[0], b[1] - a[1]};
    bool wraps = false;
    for (int k = 0; k < 2; ++k)
      if (angle[k] && std::fabs(d[k]) > kPi) {
        d[k] = wrap_angle(d[k]);
        wraps = true;
      }
    if (!wraps) {
      cur.push_back(b);
      continue;
    }
    double t = 1.0;  // where the unwrapped step leaves [−π, π]
    for (int k = 0; k < 2; ++k) {
      if (!angle[k] || d[k] == 0) continue;
      const double e = a[k] + d[k];
      if (e > kPi) t = std::min(t, (kPi - a[k]) / d[k]);
      if (e < -kPi) t = std::min(t, (-kPi - a[k]) / d[k]);
    }
    t = clip(t, 0.0, 1.0);
    const P2 exit{a[0] + t * d[0], a[1] + t * d[1]};
    cur.push_back(exit);
    pieces.push_back(std::move(cur));
    P2 entry = exit;
    for (int k = 0; k < 2; ++k)
      if (angle[k]) entry[k] = wrap_angle(exit[k] + (d[k] > 0 ? 1e-12 : -1e-12));
    cur = {entry, b};
  }
  pieces.push_back(std::move(cur));
  return pieces;
}

// Keeps at most about `budget` points in total (every k-th, plus each piece's ends).
void decimate(std::vector<std::vector<P2>>& pieces, std::size_t budget) {
  std::size_t total = 0;
  for (const auto& p : pieces) total += p.size();
  if (total <= budget) return;
  const std::size_t stride = (total + budget - 1) / budget;
  for (auto& p : pieces) {
    if (p.size() <= 2) continue;
    std::vector<P2> q;
    for (std::size_t i = 0; i < p.size(); i += stride) q.push_back(p[i]);
    if (q.back() != p.back()) q.push_back(p.back());
    p = std::move(q);
  }
}

constexpr std::size_t kPathPointBudget = 2500;

std::string path_lines(const Panel& p, const std::vector<P2>& pts, std::array<bool, 2> angle,
                       const std::string& style) {
  auto pieces = split_at_wraps(pts, angle);
  decimate(pieces, kPathPointBudget);
  std::string s;
  for (const auto& piece : pieces)
    if (piece.size() >= 2) s += polyline(p, piece, style, "path") + "\n";
  return s;
}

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

// --- acrobot ---
void draw_scenery(Acrobot, std::string& out, const Panel& p) {
  // The reachable disc (two links of 20) and the base's mount (a small triangle under the pivot).
  add(out,
      data_circle(p, 0, 0, 2 * Acrobot::kLinkDrawLength,
                  "fill=\"none\" stroke=\"#c8c8c8\" stroke-width=\"1\" stroke-dasharray=\"3 4\""));
  const double x = p.X(0), y = p.Y(0);
  add(out, "<path class=\"base\" d=\"M" + num(x) + " " + num(y) + "L" + num(x - 8) + " " +
               num(y + 13) + "L" + num(x + 8) + " " + num(y + 13) + "Z\" fill=\"#555555\"/>");
}
void draw_scenery_top(Acrobot, std::string& out, const Panel& p) {
  add(out, dot(p, 0, 0, 4, "fill=\"#ffffff\" stroke=\"#222222\" stroke-width=\"1.8\"", "base"));
}
P2 path_point(Acrobot, const Acrobot::State& x, const Panel&) {
  const auto j = Acrobot::joints(x);
  return {j.tx, j.ty};
}
void draw_pose(Acrobot, std::string& out, const Panel& p, const Acrobot::State& x,
               const PoseStyle& st) {
  const auto j = Acrobot::joints(x);
  add(out, polyline(p, {{j.bx, j.by}, {j.ex, j.ey}, {j.tx, j.ty}}, stroke(st, 3.5), st.cls));
  if (!st.dashed) {
    add(out, dot(p, j.ex, j.ey, 2.6 * st.width, "fill=\"" + st.color + "\"", st.cls));
    add(out, dot(p, j.tx, j.ty, 2.2 * st.width, "fill=\"" + st.color + "\"", st.cls));
  }
}

// --- cart-pole ---
constexpr double kCartHalfWidth = 1.0, kCartHalfHeight = 0.4;
void draw_scenery(CartPole, std::string& out, const Panel& p) {
  const double H = CartPole::H, xl = CartPole::kStateLo[0], xr = CartPole::kStateHi[0];
  add(out, line(p, xl, H, xr, H, "stroke=\"#555555\" stroke-width=\"1.5\"", "track"));
  for (double xe : {xl, xr})
    add(out, line(p, xe, H - 0.6, xe, H + 0.6, "stroke=\"#555555\" stroke-width=\"2\"", "track"));
}
void draw_scenery_top(CartPole, std::string&, const Panel&) {}
P2 path_point(CartPole, const CartPole::State& x, const Panel&) {
  const auto pl = CartPole::pole(x);
  return {pl.ex, pl.ey};
}
void draw_pose(CartPole, std::string& out, const Panel& p, const CartPole::State& x,
               const PoseStyle& st) {
  const auto pl = CartPole::pole(x);
  std::string cart = "fill=\"" + (st.dashed ? std::string("none") : st.color) + "\"" +
                     " fill-opacity=\"" + num(st.dashed ? 0.0 : 0.35 * st.opacity) + "\" " +
                     stroke(st, 1.2);
  add(out, rect(p, pl.px - kCartHalfWidth, pl.py - kCartHalfHeight, pl.px + kCartHalfWidth,
                pl.py + kCartHalfHeight, cart, st.cls));
  add(out, line(p, pl.px, pl.py, pl.ex, pl.ey, stroke(st, 3.0), st.cls));
  if (!st.dashed)
    add(out, dot(p, pl.ex, pl.ey, 2.4 * st.width, "fill=\"" + st.color + "\"", st.cls));
}

// --- car ---
void draw_scenery(Car, std::string&, const Panel&) {}
void draw_scenery_top(Car, std::string&, const Panel&) {}
P2 path_point(Car, const Car::State& x, const Panel&) {
  return {x[0], x[1]};
}
void draw_pose(Car, std::string& out, const Panel& p, const Car::State& x, const PoseStyle& st) {
  const auto c = Car::corners(x);
  std::vector<P2> pts;
  for (const auto& q : c) pts.push_back({q[0], q[1]});
  add(out, polygon(p, pts,
                   "fill=\"" + st.color + "\" fill-opacity=\"" +
                       num(st.dashed ? 0.08 : 0.3 * st.opacity) + "\" " + stroke(st, 1.2),
                   st.cls));
  // Front edge (corners 0 and 3 are front-left and front-right) drawn heavier.
  add(out, line(p, c[0][0], c[0][1], c[3][0], c[3][1], stroke(st, 2.4), st.cls));
}

// --- quadrotor (two projections) ---
void draw_scenery(Quadrotor, std::string&, const Panel&) {}
void draw_scenery_top(Quadrotor, std::string&, const Panel&) {}
P2 path_point(Quadrotor, const Quadrotor::State& x, const Panel& p) {
  return {x[p.dims[0]], x[p.dims[1]]};
}
void draw_pose(Quadrotor, std::string& out, const Panel& p, const Quadrotor::State& x,
               const PoseStyle& st) {
  const auto t = Quadrotor::arm_tips(x);
  const int a = p.dims[0], b = p.dims[1];
  add(out, line(p, t[0][a], t[0][b], t[1][a], t[1][b], stroke(st, 2.2), st.cls));
  add(out, line(p, t[2][a], t[2][b], t[3][a], t[3][b], stroke(st, 2.2), st.cls));
  if (!st.dashed)
    for (const auto& tip : t)
      add(out, dot(p, tip[a], tip[b], 1.8 * st.width, "fill=\"" + st.color + "\"", st.cls));
}

// The point the goal region is drawn around, and its radius in data units.
P2 goal_point(Acrobot, const Acrobot::State& g, const Panel& p) {
  return path_point(Acrobot{}, g, p);
}
P2 goal_point(CartPole, const CartPole::State& g, const Panel&) {
  return {g[0], CartPole::H};
}
P2 goal_point(Car, const Car::State& g, const Panel&) {
  return {g[0], g[1]};
}
P2 goal_point(Quadrotor, const Quadrotor::State& g, const Panel& p) {
  return {g[p.dims[0]], g[p.dims[1]]};
}
// Cart-pole's metric is in state space; the goal radius is not a workspace disc there.
bool draw_goal_disc(CartPole) {
  return false;
}
template <class S>
bool draw_goal_disc(S) {
  return true;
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

template <class S>
StatePanelSpec state_panel_spec(double t_end);
template <>
StatePanelSpec state_panel_spec<Acrobot>(double) {
  return {{-kPi, kPi, "θ1 (rad)", true},
          {-kPi, kPi, "θ2 (rad)", true},
          "state space (θ1, θ2)",
          {true, true},
          false};
}
template <>
StatePanelSpec state_panel_spec<CartPole>(double) {
  return {{CartPole::kWorkspaceLo[0], CartPole::kWorkspaceHi[0], "cart position x"},
          {-kPi, kPi, "pole angle θ (rad)", true},
          "state space (x, θ)",
          {false, true},
          false};
}
template <>
StatePanelSpec state_panel_spec<Car>(double t_end) {
  return {{0, t_end, "time (s)"},
          {-kPi, kPi, "heading θ (rad)", true},
          "heading over time",
          {false, true},
          true};
}
template <>
StatePanelSpec state_panel_spec<Quadrotor>(double t_end) {
  return {{0, t_end, "time (s)"}, {-5, 5, "height z"}, "height over time", {false, false}, true};
}

template <class S>
P2 state_coords(const typename S::State& x, double t) {
  if constexpr (std::is_same_v<S, Acrobot>)
    return {x[0], x[1]};
  else if constexpr (std::is_same_v<S, CartPole>)
    return {x[0], x[2]};
  else  // car: heading; quadrotor: height — both against time
    return {t, x[2]};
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
  GoalRegion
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
                     kGoalColor + "\" fill-opacity=\"0.12\" stroke=\"" + kGoalColor +
                     "\" stroke-width=\"1\" stroke-dasharray=\"3 2\"/>");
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
  // Cart-pole's workspace is a wide strip: stack its panels; the others go side by side.
  const bool stacked = std::is_same_v<S, CartPole>;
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
    } else if (std::is_same_v<S, Acrobot>) {
      sp.pw = sp.ph = ws[0].ph;  // θ1–θ2 on equal scales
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

  // ---- legend items ----
  std::vector<LegendItem> legend;
  if (!world.boxes.empty()) legend.push_back({Swatch::Obstacle, "obstacle"});
  if (rp) {
    legend.push_back({Swatch::Start, "start"});
    if (rp->goal) {
      legend.push_back({Swatch::Goal, "goal"});
      if (draw_goal_disc(S{})) legend.push_back({Swatch::GoalRegion, "goal region"});
    }
    const std::string path_name = std::is_same_v<S, Acrobot>    ? "tip path"
                                  : std::is_same_v<S, CartPole> ? "pole-tip path"
                                                                : "path";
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
    draw_scenery(S{}, body, p);
    if (rp) {
      const Replay<S>& r = *rp;
      // goal region, under the obstacles so they stay grey
      if (r.goal && draw_goal_disc(S{})) {
        const P2 g = goal_point(S{}, *r.goal, p);
        add(body,
            data_circle(p, g[0], g[1], r.goal_radius,
                        std::string("fill=\"") + kGoalColor + "\" fill-opacity=\"0.07\" stroke=\"" +
                            kGoalColor + "\" stroke-width=\"1\" stroke-dasharray=\"3 2\"",
                        "goal-region"));
      }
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
          pts.push_back(path_point(S{}, r.states[i], p));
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
        draw_pose(S{}, body, p, r.states[idx[k]], {fade_color(f), false, 1.0, 0.9, "pose"});
      }
      // segment ends
      const bool markers = r.segment_ends.size() <= kMaxSegmentMarkers;
      for (std::size_t e : r.segment_ends) {
        if (!markers) break;
        const P2 q = path_point(S{}, r.states[e], p);
        add(body, dot(p, q[0], q[1], 2.6,
                      "fill=\"#ffffff\" stroke=\"#333333\" stroke-width=\"1.2\"", "segment-end"));
      }
      if (r.goal) draw_pose(S{}, body, p, *r.goal, {kGoalColor, true, 0.8, 1.0, "goal"});
      draw_pose(S{}, body, p, r.start, {kStartColor, false, 1.0, 1.0, "start"});
      if (r.failed && r.invalid) {
        draw_pose(S{}, body, p, *r.invalid, {kFailColor, false, 1.0, 0.8, "failure"});
        const P2 q = path_point(S{}, *r.invalid, p);
        add(body, fail_marker(p, q[0], q[1]));
      }
    }
    draw_scenery_top(S{}, body, p);
    end_clip(body);
    end_panel(body, p);
  }

  // ---- state panel ----
  if (with_state) {
    const Replay<S>& r = *rp;
    const Panel& p = sp;
    begin_panel(body, p);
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

  // ---- legend and caption ----
  double yy = bottom + 2;
  if (!legend.empty()) yy += draw_legend(body, legend, pad + 8, yy, width - pad) + 4;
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

  std::string out;
  out += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  out += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + num(width, 0) + "\" height=\"" +
         num(height, 0) + "\" viewBox=\"0 0 " + num(width, 0) + " " + num(height, 0) + "\">\n";
  out += "<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n";
  if (!opt.title.empty())
    out += text(pad + 8, pad + 20, opt.title,
                std::string(kFont) + " font-size=\"16\" font-weight=\"bold\" fill=\"" + kTextColor +
                    "\" class=\"title\"") +
           "\n";
  out += body;
  out += "</svg>\n";
  return out;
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
