#pragma once
// The SVG building blocks of the pictures (render.cpp): number formatting, the palette, panels
// (a plot area with its data ranges, frame, ticks and clip path) and the shapes drawn in them.
// Internal to src/viz.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "mpcmpnet/core/math.hpp"

namespace mpcmpnet::viz {

// ------------------------------------------------------------------------------------------
// Small SVG helpers
// ------------------------------------------------------------------------------------------

using P2 = std::array<double, 2>;

// Fixed-point with at most `decimals` decimals, trailing zeros trimmed ("12.5", "3", "-0.25").
inline std::string num(double v, int decimals = 2) {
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

inline std::string escape_xml(const std::string& s) {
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
inline constexpr const char* kObstacleFill = "#9e9e9e";
inline constexpr const char* kObstacleStroke = "#616161";
inline constexpr const char* kStartColor = "#1a9641";
inline constexpr const char* kGoalColor = "#d7191c";
inline constexpr const char* kPathColor = "#f28e2b";
// A plan whose segments say which stage made them (plan.hpp, SegmentStage): the path drawn
// per stage, CEM towards learned targets in the path colour.
inline constexpr const char* kShootingPathColor = "#b07aa1";
inline constexpr const char* kSearchPathColor = "#9c755f";
// More segment ends than this hide the path under their markers: none are drawn.
inline constexpr std::size_t kMaxSegmentMarkers = 40;
inline constexpr const char* kFailColor = "#d7191c";
inline constexpr const char* kFrameColor = "#333333";
inline constexpr const char* kGridColor = "#e6e6e6";
inline constexpr const char* kMinorGridColor = "#f3f3f3";
// Series colours of the charts (box plots, curves).
inline constexpr const char* kSeriesColors[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd",
                                                "#8c564b", "#d62728", "#7f7f7f", "#17becf",
                                                "#bcbd22", "#e377c2"};
inline constexpr const char* kTextColor = "#222222";

// Robot poses fade from light (early) to dark (late) blue.
inline std::string fade_color(double f) {
  f = clip(f, 0.0, 1.0);
  const int lo[3] = {189, 215, 238}, hi[3] = {8, 48, 107};
  char buf[16];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x",
                static_cast<int>(std::lround(lo[0] + f * (hi[0] - lo[0]))),
                static_cast<int>(std::lround(lo[1] + f * (hi[1] - lo[1]))),
                static_cast<int>(std::lround(lo[2] + f * (hi[2] - lo[2]))));
  return buf;
}

struct Tick {
  double value;
  std::string label;  // empty: a grid line only
};

struct Axis {
  double lo = 0, hi = 1;
  std::string label;
  bool angle = false;       // ticks at multiples of π/2
  bool log = false;         // log10 scale (lo > 0)
  std::vector<Tick> fixed{};  // the ticks to draw; empty: chosen by ticks()
  bool show_ticks = true;   // false: no ticks or tick labels (e.g. a categorical axis)
  double t(double v) const { return log ? std::log10(std::max(v, lo)) : v; }
};

// A plot area in pixels with its data ranges. `dims` says which workspace coordinates a
// workspace panel shows (x–y, or x–z for the side view of a 3-D workspace).
struct Panel {
  double ox = 0, oy = 0, pw = 0, ph = 0;
  Axis ax, ay;
  std::string title;
  std::array<int, 2> dims{0, 1};
  std::string clip_id;
  bool grid = false;
  bool axes = true;  // ticks and axis labels (a 3-D view draws its own)

  double X(double x) const {
    return ox + (ax.t(x) - ax.t(ax.lo)) / (ax.t(ax.hi) - ax.t(ax.lo)) * pw;
  }
  double Y(double y) const {  // +y up
    return oy + (ay.t(ay.hi) - ay.t(y)) / (ay.t(ay.hi) - ay.t(ay.lo)) * ph;
  }
  double S() const { return pw / (ax.hi - ax.lo); }  // pixels per x unit
  std::string xy(double x, double y) const { return num(X(x)) + "," + num(Y(y)); }
};

// Margins around each plot area (tick labels, axis labels, panel title).
inline constexpr double kMarginL = 58, kMarginR = 16, kMarginT = 26, kMarginB = 42;

inline void add(std::string& out, const std::string& s) {
  out += s;
  out += '\n';
}

inline std::string line(const Panel& p, double x1, double y1, double x2, double y2,
                        const std::string& style, const std::string& cls = "") {
  return "<line" + (cls.empty() ? std::string() : " class=\"" + cls + "\"") + " x1=\"" +
         num(p.X(x1)) + "\" y1=\"" + num(p.Y(y1)) + "\" x2=\"" + num(p.X(x2)) + "\" y2=\"" +
         num(p.Y(y2)) + "\" " + style + "/>";
}

inline std::string points_attr(const Panel& p, const std::vector<P2>& pts) {
  std::string s;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (i) s += ' ';
    s += p.xy(pts[i][0], pts[i][1]);
  }
  return s;
}

inline std::string polyline(const Panel& p, const std::vector<P2>& pts, const std::string& style,
                            const std::string& cls = "") {
  return "<polyline" + (cls.empty() ? std::string() : " class=\"" + cls + "\"") + " points=\"" +
         points_attr(p, pts) + "\" fill=\"none\" " + style + "/>";
}

inline std::string polygon(const Panel& p, const std::vector<P2>& pts, const std::string& style,
                           const std::string& cls = "") {
  return "<polygon" + (cls.empty() ? std::string() : " class=\"" + cls + "\"") + " points=\"" +
         points_attr(p, pts) + "\" " + style + "/>";
}

// Axis-aligned rectangle given by data corners.
inline std::string rect(const Panel& p, double x0, double y0, double x1, double y1,
                        const std::string& style, const std::string& cls = "") {
  const double px0 = p.X(std::min(x0, x1)), px1 = p.X(std::max(x0, x1));
  const double py0 = p.Y(std::max(y0, y1)), py1 = p.Y(std::min(y0, y1));
  return "<rect" + (cls.empty() ? std::string() : " class=\"" + cls + "\"") + " x=\"" + num(px0) +
         "\" y=\"" + num(py0) + "\" width=\"" + num(px1 - px0) + "\" height=\"" + num(py1 - py0) +
         "\" " + style + "/>";
}

// Circle at a data point with a radius in pixels.
inline std::string dot(const Panel& p, double x, double y, double r_px, const std::string& style,
                       const std::string& cls = "") {
  return "<circle" + (cls.empty() ? std::string() : " class=\"" + cls + "\"") + " cx=\"" +
         num(p.X(x)) + "\" cy=\"" + num(p.Y(y)) + "\" r=\"" + num(r_px) + "\" " + style + "/>";
}

// Circle at a data point with a radius in data units (equal-aspect panels only).
inline std::string data_circle(const Panel& p, double x, double y, double r,
                               const std::string& style, const std::string& cls = "") {
  return dot(p, x, y, r * p.S(), style, cls);
}

// A red "x" marking where a replay became invalid.
inline std::string fail_marker(const Panel& p, double x, double y) {
  const double cx = p.X(x), cy = p.Y(y), h = 6;
  return "<path class=\"failure\" d=\"M" + num(cx - h) + " " + num(cy - h) + "L" + num(cx + h) +
         " " + num(cy + h) + "M" + num(cx - h) + " " + num(cy + h) + "L" + num(cx + h) + " " +
         num(cy - h) + "\" stroke=\"" + kFailColor + "\" stroke-width=\"2.5\" fill=\"none\"/>";
}

inline std::string text(double x, double y, const std::string& s, const std::string& attrs) {
  return "<text x=\"" + num(x) + "\" y=\"" + num(y) + "\" " + attrs + ">" + escape_xml(s) +
         "</text>";
}

inline std::string tick_label(double v, int decimals) {
  char buf[48];
  if (decimals < 0)
    std::snprintf(buf, sizeof buf, "%g", v);
  else
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

// A log axis a little beyond [min_positive, max_value], so nothing sits on the frame. Grid
// lines at 1–9 × 10^k; labels at 10^k, also at 2× and 5× over up to 3 decades, and at every
// multiple when the range is narrower than that.
inline Axis log_axis(double min_positive, double max_value, const std::string& label = "") {
  Axis a;
  a.label = label;
  a.log = true;
  a.lo = min_positive / 1.3;
  a.hi = std::max(max_value, min_positive) * 1.3;
  const double decades = std::log10(a.hi / a.lo);
  const int lo_e = static_cast<int>(std::floor(std::log10(a.lo)));
  const int hi_e = static_cast<int>(std::floor(std::log10(a.hi)));
  int labels = 0;
  for (int e = lo_e; e <= hi_e; ++e)
    for (int k = 1; k <= 9; ++k) {
      const double v = k * std::pow(10.0, e);
      if (v < a.lo * (1 - 1e-9) || v > a.hi * (1 + 1e-9) || (decades > 6 && k != 1)) continue;
      const bool labelled = k == 1 || (decades <= 3 && (k == 2 || k == 5));
      a.fixed.push_back({v, labelled ? tick_label(v, -1) : ""});
      labels += labelled;
    }
  if (labels < 2)
    for (auto& t : a.fixed) t.label = tick_label(t.value, -1);
  return a;
}

// A linear axis over [vmin, vmax] padded by 5 % (not below 0 for non-negative data), its ends
// and ticks on steps of 1, 2 or 5 × 10^k.
inline Axis padded_linear_axis(double vmin, double vmax, const std::string& label = "") {
  Axis a;
  a.label = label;
  if (!(vmax > vmin)) {
    const double pad = std::max(1.0, std::fabs(vmin) * 0.1);
    vmin -= pad;
    vmax += pad;
  } else {
    const double pad = 0.05 * (vmax - vmin);
    vmin = vmin >= 0 ? std::max(0.0, vmin - pad) : vmin - pad;
    vmax += pad;
  }
  const double raw = (vmax - vmin) / 5;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  const double step = (f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10) * mag;
  a.lo = std::floor(vmin / step) * step;
  a.hi = std::ceil(vmax / step) * step;
  const int decimals = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  for (double v = a.lo; v <= a.hi + step * 1e-6; v += step)
    a.fixed.push_back({v, tick_label(v, decimals)});
  return a;
}

// The axis' ticks: its fixed ones, or "nice" ticks: steps of 1, 2, 2.5 or 5 × 10^k, about five
// per axis; multiples of π/2 for angles; powers of ten on a log axis.
inline std::vector<std::pair<double, std::string>> ticks(const Axis& a) {
  std::vector<std::pair<double, std::string>> t;
  if (!a.show_ticks) return t;
  if (!a.fixed.empty()) {
    for (const Tick& k : a.fixed) t.emplace_back(k.value, k.label);
    return t;
  }
  if (a.log) {
    for (double e = std::ceil(std::log10(a.lo) - 1e-9); e <= std::log10(a.hi) + 1e-9; e += 1)
      t.emplace_back(std::pow(10.0, e), "1e" + tick_label(e, 0));
    return t;
  }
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

inline constexpr const char* kFont = "font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\"";

// Frame, ticks, tick labels, axis labels, title, clip path; opens the clipped group.
inline void begin_panel(std::string& out, const Panel& p) {
  add(out, "<g class=\"panel\">");
  add(out, "<clipPath id=\"" + p.clip_id + "\"><rect x=\"" + num(p.ox) + "\" y=\"" + num(p.oy) +
               "\" width=\"" + num(p.pw) + "\" height=\"" + num(p.ph) + "\"/></clipPath>");
  add(out, "<rect x=\"" + num(p.ox) + "\" y=\"" + num(p.oy) + "\" width=\"" + num(p.pw) +
               "\" height=\"" + num(p.ph) + "\" fill=\"#ffffff\"/>");
  const auto xt = p.axes ? ticks(p.ax) : std::vector<std::pair<double, std::string>>{};
  const auto yt = p.axes ? ticks(p.ay) : std::vector<std::pair<double, std::string>>{};
  if (p.grid) {
    for (const auto& [v, s] : xt)
      add(out, "<line x1=\"" + num(p.X(v)) + "\" y1=\"" + num(p.oy) + "\" x2=\"" + num(p.X(v)) +
                   "\" y2=\"" + num(p.oy + p.ph) + "\" stroke=\"" +
                   (s.empty() ? kMinorGridColor : kGridColor) + "\" stroke-width=\"1\"/>");
    for (const auto& [v, s] : yt)
      add(out, "<line x1=\"" + num(p.ox) + "\" y1=\"" + num(p.Y(v)) + "\" x2=\"" +
                   num(p.ox + p.pw) + "\" y2=\"" + num(p.Y(v)) + "\" stroke=\"" +
                   (s.empty() ? kMinorGridColor : kGridColor) + "\" stroke-width=\"1\"/>");
  }
  const std::string tick_style = std::string("stroke=\"") + kFrameColor + "\" stroke-width=\"1\"";
  const std::string label_style =
      std::string(kFont) + " font-size=\"11\" fill=\"" + kTextColor + "\"";
  for (const auto& [v, s] : xt) {
    if (s.empty()) continue;  // a grid line only
    const double x = p.X(v), y = p.oy + p.ph;
    add(out, "<line x1=\"" + num(x) + "\" y1=\"" + num(y) + "\" x2=\"" + num(x) + "\" y2=\"" +
                 num(y + 4) + "\" " + tick_style + "/>");
    add(out, text(x, y + 16, s, label_style + " text-anchor=\"middle\""));
  }
  for (const auto& [v, s] : yt) {
    if (s.empty()) continue;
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

// A whole picture: the XML header, the <svg> element, a white background, an optional bold
// title at (title_x, title_y), the body.
inline std::string svg_document(double width, double height, const std::string& body,
                                const std::string& title = "", double title_x = 12,
                                double title_y = 24, int title_size = 15) {
  std::string out = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  out += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + num(width, 0) + "\" height=\"" +
         num(height, 0) + "\" viewBox=\"0 0 " + num(width, 0) + " " + num(height, 0) + "\">\n";
  out += "<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n";
  if (!title.empty())
    out += text(title_x, title_y, title,
                std::string(kFont) + " font-size=\"" + std::to_string(title_size) +
                    "\" font-weight=\"bold\" fill=\"" + kTextColor + "\" class=\"title\"") +
           "\n";
  out += body;
  out += "</svg>\n";
  return out;
}

// A legend entry of a chart at (x, y): a line (or, with `box`, a filled square) in `color`,
// then the label; returns the x after it.
inline double legend_entry(std::string& out, double x, double y, const std::string& color,
                           const std::string& label, bool dashed = false, bool box = false) {
  if (box)
    add(out, "<rect x=\"" + num(x) + "\" y=\"" + num(y - 10) +
                 "\" width=\"12\" height=\"12\" fill=\"" + color +
                 "\" fill-opacity=\"0.6\" stroke=\"#333333\"/>");
  else
    add(out, "<line x1=\"" + num(x) + "\" y1=\"" + num(y - 4) + "\" x2=\"" + num(x + 20) +
                 "\" y2=\"" + num(y - 4) + "\" stroke=\"" + color + "\" stroke-width=\"2\"" +
                 (dashed ? " stroke-dasharray=\"6,4\"" : "") + "/>");
  const double tx = x + (box ? 17 : 26);
  add(out,
      text(tx, y, label, std::string(kFont) + " font-size=\"11\" fill=\"" + kTextColor + "\""));
  return tx + 7.0 * static_cast<double>(label.size()) + 14;
}

// Closes the clipped group; what is drawn after it (markers) may overhang the frame.
inline void end_clip(std::string& out) {
  add(out, "</g>");
}

// Draws the frame over everything and closes the panel.
inline void end_panel(std::string& out, const Panel& p) {
  add(out, "<rect x=\"" + num(p.ox) + "\" y=\"" + num(p.oy) + "\" width=\"" + num(p.pw) +
               "\" height=\"" + num(p.ph) + "\" fill=\"none\" stroke=\"" + kFrameColor +
               "\" stroke-width=\"1.2\"/>");
  add(out, "</g>");
}

// Splits a 2-D polyline where an angle coordinate wraps (a jump of more than π), ending the
// piece on the border and starting the next one on the opposite border.
inline std::vector<std::vector<P2>> split_at_wraps(const std::vector<P2>& pts,
                                                   std::array<bool, 2> angle) {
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
inline void decimate(std::vector<std::vector<P2>>& pieces, std::size_t budget) {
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

inline constexpr std::size_t kPathPointBudget = 2500;

inline std::string path_lines(const Panel& p, const std::vector<P2>& pts, std::array<bool, 2> angle,
                              const std::string& style) {
  auto pieces = split_at_wraps(pts, angle);
  decimate(pieces, kPathPointBudget);
  std::string s;
  for (const auto& piece : pieces)
    if (piece.size() >= 2) s += polyline(p, piece, style, "path") + "\n";
  return s;
}

}  // namespace mpcmpnet::viz
