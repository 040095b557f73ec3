#include "view3d.hpp"

#include <algorithm>
#include <cmath>

namespace mpcmpnet::viz {

namespace {

// The camera looks at the box from azimuth −60° and elevation 30°: from +x, −y and above, so
// the faces x = hi, y = lo and z = hi of every box face it. `c` points from the scene towards
// the camera; (r, w) are the screen's right and up directions (r × w = c).
constexpr double kAzimuth = -60.0 * kPi / 180.0;
constexpr double kElevation = 30.0 * kPi / 180.0;

struct Camera {
  P3 c, r, w;
  Camera() {
    const double ca = std::cos(kAzimuth), sa = std::sin(kAzimuth);
    const double ce = std::cos(kElevation), se = std::sin(kElevation);
    c = {ce * ca, ce * sa, se};
    r = {-sa, ca, 0};
    w = {-se * ca, -se * sa, ce};
  }
  P2 screen(const P3& p) const {
    return {p[0] * r[0] + p[1] * r[1] + p[2] * r[2], p[0] * w[0] + p[1] * w[1] + p[2] * w[2]};
  }
  double depth(const P3& p) const { return p[0] * c[0] + p[1] * c[1] + p[2] * c[2]; }
};

const Camera& camera() {
  static const Camera cam;
  return cam;
}

P3 corner(const P3& lo, const P3& hi, int bits) {
  return {bits & 1 ? hi[0] : lo[0], bits & 2 ? hi[1] : lo[1], bits & 4 ? hi[2] : lo[2]};
}

// Whether the box hides the point q: the ray from q towards the camera enters the box.
bool hides(const Box& b, const P3& q) {
  const P3& d = camera().c;
  double t0 = 0, t1 = 1e300;
  for (int k = 0; k < 3; ++k) {
    if (std::fabs(d[k]) < 1e-12) {
      if (q[k] < b.lo[k] || q[k] > b.hi[k]) return false;
      continue;
    }
    double a = (b.lo[k] - q[k]) / d[k], e = (b.hi[k] - q[k]) / d[k];
    if (a > e) std::swap(a, e);
    t0 = std::max(t0, a);
    t1 = std::min(t1, e);
  }
  return t0 > 1e-9 && t0 <= t1;
}

bool hidden(const World& w, const P3& q) {
  for (const Box& b : w.boxes)
    if (hides(b, q)) return true;
  return false;
}

// A grey of lightness `l` (0 black … 1 white) mixed towards white by `fade`.
std::string grey(double l, double fade) {
  const double v = l + (1 - l) * clip(fade, 0.0, 1.0);
  const int g = static_cast<int>(std::lround(255 * clip(v, 0.0, 1.0)));
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", g, g, g);
  return buf;
}

std::string poly(const Panel& p, const std::vector<P3>& pts, const std::string& style,
                 const char* cls) {
  const Camera& cam = camera();
  std::vector<P2> q;
  q.reserve(pts.size());
  for (const P3& x : pts) q.push_back(cam.screen(x));
  return polygon(p, q, style, cls);
}

std::string seg3(const Panel& p, const P3& a, const P3& b, const std::string& style,
                 const char* cls = "") {
  const Camera& cam = camera();
  const P2 s = cam.screen(a), e = cam.screen(b);
  return line(p, s[0], s[1], e[0], e[1], style, cls);
}

// Back-to-front order of boxes: where two boxes overlap on screen, one is separated from the
// other along some axis and the one on the camera's side of that axis is drawn later; boxes
// that intersect (or a cycle) fall back to the depth of their centres.
std::vector<std::size_t> paint_order(const std::vector<Box>& boxes) {
  const Camera& cam = camera();
  const std::size_t n = boxes.size();
  std::vector<double> depth(n);
  std::vector<std::array<double, 4>> extent(n);  // screen bounding box
  for (std::size_t i = 0; i < n; ++i) {
    P3 mid;
    for (int k = 0; k < 3; ++k) mid[k] = 0.5 * (boxes[i].lo[k] + boxes[i].hi[k]);
    depth[i] = cam.depth(mid);
    extent[i] = {1e300, -1e300, 1e300, -1e300};
    for (int b = 0; b < 8; ++b) {
      const P2 s = cam.screen(corner(boxes[i].lo, boxes[i].hi, b));
      extent[i] = {std::min(extent[i][0], s[0]), std::max(extent[i][1], s[0]),
                   std::min(extent[i][2], s[1]), std::max(extent[i][3], s[1])};
    }
  }
  // after[i]: the boxes drawn after i (i is behind them where they overlap on screen).
  std::vector<std::vector<std::size_t>> after(n);
  std::vector<int> blockers(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const auto &a = extent[i], &b = extent[j];
      if (a[1] < b[0] || b[1] < a[0] || a[3] < b[2] || b[3] < a[2]) continue;
      int behind = 0;  // +1: i behind j, −1: j behind i
      for (int k = 0; k < 3 && behind == 0; ++k) {
        const double ck = cam.c[k];
        if (std::fabs(ck) < 1e-12) continue;
        if (boxes[i].hi[k] <= boxes[j].lo[k]) behind = ck > 0 ? 1 : -1;
        if (boxes[j].hi[k] <= boxes[i].lo[k]) behind = ck > 0 ? -1 : 1;
      }
      if (behind == 0) behind = depth[i] < depth[j] ? 1 : -1;
      const std::size_t first = behind > 0 ? i : j, second = behind > 0 ? j : i;
      after[first].push_back(second);
      ++blockers[second];
    }
  std::vector<std::size_t> order;
  std::vector<bool> done(n, false);
  while (order.size() < n) {
    // The farthest box with nothing left to draw before it; on a cycle, the farthest box.
    std::size_t pick = n;
    for (std::size_t i = 0; i < n; ++i)
      if (!done[i] && blockers[i] == 0 && (pick == n || depth[i] < depth[pick])) pick = i;
    if (pick == n)
      for (std::size_t i = 0; i < n; ++i)
        if (!done[i] && (pick == n || depth[i] < depth[pick])) pick = i;
    done[pick] = true;
    order.push_back(pick);
    for (std::size_t j : after[pick]) --blockers[j];
  }
  return order;
}

}  // namespace

Panel view3d_panel(const P3& lo, const P3& hi, double height_px) {
  const Camera& cam = camera();
  double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300;
  for (int b = 0; b < 8; ++b) {
    const P2 s = cam.screen(corner(lo, hi, b));
    u0 = std::min(u0, s[0]);
    u1 = std::max(u1, s[0]);
    v0 = std::min(v0, s[1]);
    v1 = std::max(v1, s[1]);
  }
  // Room for the axis labels outside the box.
  const double m = 0.09 * std::max(u1 - u0, v1 - v0);
  Panel p;
  p.ax = {u0 - m, u1 + m, ""};
  p.ay = {v0 - m, v1 + m, ""};
  p.axes = false;
  p.ph = height_px;
  p.pw = height_px * (p.ax.hi - p.ax.lo) / (p.ay.hi - p.ay.lo);
  return p;
}

void draw_view3d(std::string& out, const Panel& p, const World& world, const View3dScene& sc) {
  const Camera& cam = camera();
  const P3 &lo = sc.lo, &hi = sc.hi;
  const double floor_z = lo[2];

  // The floor: a grid at whole units, the path's shadow, the drop lines.
  const std::string grid_style = "stroke=\"#e3e3e3\" stroke-width=\"1\"";
  for (double x = std::ceil(lo[0]); x <= hi[0] + 1e-9; x += 1)
    add(out, seg3(p, {x, lo[1], floor_z}, {x, hi[1], floor_z}, grid_style));
  for (double y = std::ceil(lo[1]); y <= hi[1] + 1e-9; y += 1)
    add(out, seg3(p, {lo[0], y, floor_z}, {hi[0], y, floor_z}, grid_style));
  // The three edges behind everything (where the back faces meet), then the others last.
  const auto face_visible = [&](int k, bool high) { return high ? cam.c[k] > 0 : cam.c[k] < 0; };
  std::vector<std::array<int, 2>> front_edges;
  for (int a = 0; a < 8; ++a)
    for (int k = 0; k < 3; ++k) {
      if (a & (1 << k)) continue;
      const int b = a | (1 << k);
      // The edge lies on the faces of the two other axes at its corner's sides.
      bool back = true;
      for (int m = 0; m < 3; ++m)
        if (m != k && face_visible(m, (a >> m) & 1)) back = false;
      if (back)
        add(out,
            seg3(p, corner(lo, hi, a), corner(lo, hi, b), "stroke=\"#9a9a9a\" stroke-width=\"1\""));
      else
        front_edges.push_back({a, b});
    }
  if (sc.path.size() >= 2) {
    std::vector<P2> shadow;
    shadow.reserve(sc.path.size());
    for (const P3& q : sc.path) shadow.push_back(cam.screen({q[0], q[1], floor_z}));
    add(out, polyline(p, shadow, "stroke=\"#cdcdcd\" stroke-width=\"2.2\"", "shadow"));
  }
  for (const auto& q : {sc.start, sc.goal}) {
    if (!q) continue;
    add(out, seg3(p, *q, {(*q)[0], (*q)[1], floor_z},
                  "stroke=\"#8a8a8a\" stroke-width=\"1\" stroke-dasharray=\"2 3\"", "drop-line"));
    const P2 f = cam.screen({(*q)[0], (*q)[1], floor_z});
    add(out, dot(p, f[0], f[1], 2.2, "fill=\"#8a8a8a\"", "drop-line"));
  }
  if (sc.goal && sc.goal_radius > 0) {
    const P2 g = cam.screen(*sc.goal);
    // An orthographic view draws a ball as a disc of its radius.
    add(out, data_circle(p, g[0], g[1], sc.goal_radius,
                         std::string("fill=\"") + kGoalColor + "\" fill-opacity=\"0.13\"",
                         "goal-region"));
  }

  // Obstacles, back to front; lighter with distance.
  double dmin = 1e300, dmax = -1e300;
  for (int b = 0; b < 8; ++b) {
    const double d = cam.depth(corner(lo, hi, b));
    dmin = std::min(dmin, d);
    dmax = std::max(dmax, d);
  }
  const double lightness[3] = {0.56, 0.44, 0.74};  // faces normal to x, y, z
  for (std::size_t i : paint_order(world.boxes)) {
    const Box& b = world.boxes[i];
    P3 mid;
    for (int k = 0; k < 3; ++k) mid[k] = 0.5 * (b.lo[k] + b.hi[k]);
    const double fade = 0.55 * (dmax - cam.depth(mid)) / std::max(1e-9, dmax - dmin);
    for (int k = 0; k < 3; ++k) {
      const bool high = cam.c[k] > 0;
      // The face's four corners in order around it.
      const int k1 = (k + 1) % 3, k2 = (k + 2) % 3;
      std::vector<P3> f;
      for (const auto& [s1, s2] : {std::pair{0, 0}, {1, 0}, {1, 1}, {0, 1}}) {
        P3 q;
        q[k] = high ? b.hi[k] : b.lo[k];
        q[k1] = s1 ? b.hi[k1] : b.lo[k1];
        q[k2] = s2 ? b.hi[k2] : b.lo[k2];
        f.push_back(q);
      }
      add(out, poly(p, f,
                    "fill=\"" + grey(lightness[k], fade) + "\" stroke=\"" + grey(0.3, fade) +
                        "\" stroke-width=\"0.8\" stroke-linejoin=\"round\"",
                    "obstacle"));
    }
  }

  // The path, by runs of the same colour and visibility.
  const std::size_t n = sc.path.size();
  std::vector<bool> vis(n);
  for (std::size_t i = 0; i < n; ++i) vis[i] = !hidden(world, sc.path[i]);
  for (std::size_t i = 0; i + 1 < n;) {
    std::size_t j = i + 1;
    while (j + 1 < n && vis[j + 1] == vis[i + 1] && sc.path_color[j + 1] == sc.path_color[i + 1])
      ++j;
    std::vector<P2> pts;
    for (std::size_t k = i; k <= j; ++k) pts.push_back(cam.screen(sc.path[k]));
    const std::string& color = sc.path_color[i + 1];
    add(out, polyline(p, pts,
                      vis[i + 1]
                          ? "stroke=\"" + color + "\" stroke-width=\"2\" stroke-linejoin=\"round\""
                          : "stroke=\"" + color +
                                "\" stroke-width=\"1.3\" stroke-opacity=\"0.6\" "
                                "stroke-dasharray=\"3 3\"",
                      vis[i + 1] ? "path" : "path-hidden"));
    i = j;
  }
  for (const auto& pose : sc.poses) {
    const bool v = !hidden(world, pose.at);
    std::string st = "stroke=\"" + pose.color + "\" stroke-width=\"" + num(2.2 * pose.width) +
                     "\" stroke-linecap=\"round\"";
    if (pose.dashed) st += " stroke-dasharray=\"4 3\"";
    if (!v) st += " stroke-opacity=\"0.35\"";
    for (const auto& l : pose.lines) add(out, seg3(p, l[0], l[1], st, "pose"));
  }
  if (sc.start) {
    const P2 s = cam.screen(*sc.start);
    add(out, dot(p, s[0], s[1], 3.5, std::string("fill=\"") + kStartColor + "\"", "start"));
  }
  if (sc.goal) {
    const P2 g = cam.screen(*sc.goal);
    add(out, dot(p, g[0], g[1], 4,
                 std::string("fill=\"none\" stroke=\"") + kGoalColor +
                     "\" stroke-width=\"1.6\" stroke-dasharray=\"3 2\"",
                 "goal"));
  }
  if (sc.failure) {
    const P2 q = cam.screen(*sc.failure);
    add(out, fail_marker(p, q[0], q[1]));
  }

  // The box's front edges over everything, and the axes' names and ends on three edges.
  for (const auto& [a, b] : front_edges)
    add(out,
        seg3(p, corner(lo, hi, a), corner(lo, hi, b), "stroke=\"#b5b5b5\" stroke-width=\"0.8\""));
  const std::string label = std::string(kFont) + " font-size=\"11\" fill=\"" + kTextColor + "\"";
  const auto label_edge = [&](const P3& a, const P3& b, const char* name, P2 offset_px) {
    const P2 sa = cam.screen(a), sb = cam.screen(b);
    const P2 mid{0.5 * (sa[0] + sb[0]), 0.5 * (sa[1] + sb[1])};
    add(out, text(p.X(mid[0]) + offset_px[0], p.Y(mid[1]) + offset_px[1], name,
                  label + " font-style=\"italic\" text-anchor=\"middle\""));
  };
  // x along the front floor edge (y = lo), y along the right floor edge (x = hi), z up the
  // left edge (x = lo, y = lo).
  label_edge({lo[0], lo[1], floor_z}, {hi[0], lo[1], floor_z}, "x", {-6, 16});
  label_edge({hi[0], lo[1], floor_z}, {hi[0], hi[1], floor_z}, "y", {10, 14});
  label_edge({lo[0], lo[1], lo[2]}, {lo[0], lo[1], hi[2]}, "z", {-12, 0});
  const auto end_label = [&](const P3& q, double v, P2 off) {
    const P2 s = cam.screen(q);
    add(out,
        text(p.X(s[0]) + off[0], p.Y(s[1]) + off[1], num(v, 1),
             std::string(kFont) + " font-size=\"10\" fill=\"#666666\" text-anchor=\"middle\""));
  };
  end_label({lo[0], lo[1], floor_z}, lo[0], {-6, 14});
  end_label({hi[0], lo[1], floor_z}, hi[0], {0, 16});
  end_label({hi[0], hi[1], floor_z}, hi[1], {12, 10});
  end_label({lo[0], lo[1], hi[2]}, hi[2], {-14, 4});
}

}  // namespace mpcmpnet::viz
