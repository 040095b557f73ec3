// The report's box plots (include/mpcmpnet/bench/results_report.hpp), drawn with the one SVG
// writer (src/viz/svg.hpp).
#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "../viz/svg.hpp"
#include "mpcmpnet/bench/results_report.hpp"
#include "report_format.hpp"

namespace mpcmpnet::bench {

// ---- box plots ---------------------------------------------------------------------------------
namespace {

// Linear interpolation between order statistics (R type 7, numpy's default).
double quantile(const std::vector<double>& sorted, double q) {
  const double h = (sorted.size() - 1) * q;
  const std::size_t lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (h - lo) * (sorted[hi] - sorted[lo]);
}

}  // namespace

BoxStats box_stats(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  BoxStats b;
  b.n = static_cast<int>(v.size());
  if (v.empty()) return b;
  std::sort(v.begin(), v.end());
  b.q1 = quantile(v, 0.25);
  b.median = quantile(v, 0.5);
  b.q3 = quantile(v, 0.75);
  const double iqr = b.q3 - b.q1;
  const double lo_fence = b.q1 - 1.5 * iqr, hi_fence = b.q3 + 1.5 * iqr;
  b.whisker_low = b.q1;
  b.whisker_high = b.q3;
  for (double x : v) {
    if (x < lo_fence || x > hi_fence) {
      b.outliers.push_back(x);
    } else {
      b.whisker_low = std::min(b.whisker_low, x);
      b.whisker_high = std::max(b.whisker_high, x);
    }
  }
  return b;
}

namespace {

std::string num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", x);
  return buf;
}

// "SST (to ≤1.2× expert)" → "SST", "(to ≤1.2× expert)".
std::vector<std::string> label_lines(const std::string& label) {
  const auto paren = label.find(" (");
  if (paren == std::string::npos || label.size() <= 12) return {label};
  return {label.substr(0, paren), label.substr(paren + 1)};
}

}  // namespace

std::string box_plot_svg(const BoxPlot& p) {
  const std::size_t n_series = std::max<std::size_t>(1, p.series.size());
  const std::size_t n_groups = std::max<std::size_t>(1, p.groups.size());
  const double box_w = 26, box_gap = 10;
  const double boxes_w = n_series * box_w + (n_series - 1) * box_gap;
  const double left = 70, right = 20, top = 44, plot_h = 260, bottom = 104;
  // At least 480 px wide, so the legend and the note fit.
  const double group_w = std::max({112.0, boxes_w + 40, (480 - left - right) / n_groups});
  const double width = left + group_w * n_groups + right;
  const double height = top + plot_h + bottom;
  const double plot_bottom = top + plot_h;

  double vmin = INFINITY, vmax = -INFINITY, min_positive = INFINITY;
  for (const auto& g : p.groups)
    for (const auto& values : g.values)
      for (double v : values) {
        if (!std::isfinite(v)) continue;
        vmin = std::min(vmin, v);
        vmax = std::max(vmax, v);
        if (v > 0) min_positive = std::min(min_positive, v);
      }
  viz::Panel panel;
  panel.ox = left;
  panel.oy = top;
  panel.pw = group_w * n_groups;
  panel.ph = plot_h;
  const std::string y_label = p.y_label + (p.log_y ? " — log scale" : "");
  if (p.log_y) {
    if (!std::isfinite(min_positive)) min_positive = vmax = 1;
    panel.ay = viz::log_axis(min_positive, vmax, y_label);
  } else {
    if (!std::isfinite(vmin)) vmin = 0, vmax = 1;
    panel.ay = viz::padded_linear_axis(vmin, vmax, y_label);
  }
  panel.ax = viz::Axis{0, static_cast<double>(n_groups), ""};
  panel.ax.show_ticks = false;  // the groups are named below the frame
  panel.grid = true;
  panel.clip_id = "boxes";
  auto y_of = [&](double v) {
    return std::clamp(panel.Y(std::clamp(v, panel.ay.lo, panel.ay.hi)), top, plot_bottom);
  };

  std::ostringstream o;
  std::string frame;
  viz::begin_panel(frame, panel);
  o << frame;
  // Each box's statistics, once for the box and for its count below the frame.
  std::vector<std::vector<BoxStats>> stats(p.groups.size());
  for (std::size_t g = 0; g < p.groups.size(); ++g)
    for (std::size_t s = 0; s < n_series; ++s)
      stats[g].push_back(
          box_stats(s < p.groups[g].values.size() ? p.groups[g].values[s] : std::vector<double>{}));
  for (std::size_t g = 0; g < p.groups.size(); ++g) {
    const BoxGroup& group = p.groups[g];
    const double gx = left + g * group_w, cx = gx + group_w / 2;
    if (g > 0)
      o << "<line x1=\"" << num(gx) << "\" y1=\"" << num(top) << "\" x2=\"" << num(gx) << "\" y2=\""
        << num(plot_bottom) << "\" stroke=\"#eeeeee\"/>\n";
    for (std::size_t s = 0; s < n_series; ++s) {
      const double bx = cx - boxes_w / 2 + s * (box_w + box_gap), mid = bx + box_w / 2;
      const std::string color = s < p.series.size() ? p.series[s].color : "#4c72b0";
      const BoxStats& b = stats[g][s];
      if (b.n == 0) continue;
      const std::string series_name = s < p.series.size() ? p.series[s].name : "";
      o << "<g><title>"
        << viz::escape_xml(group.label + (series_name.empty() ? "" : ", " + series_name))
        << ": n=" << b.n << ", median " << fmt_num(b.median) << "</title>\n";
      for (const auto& [from, to] :
           {std::pair(b.q3, b.whisker_high), std::pair(b.q1, b.whisker_low)}) {
        o << "<line x1=\"" << num(mid) << "\" y1=\"" << num(y_of(from)) << "\" x2=\"" << num(mid)
          << "\" y2=\"" << num(y_of(to)) << "\" stroke=\"#333\"/>\n";
        o << "<line x1=\"" << num(mid - box_w / 4) << "\" y1=\"" << num(y_of(to)) << "\" x2=\""
          << num(mid + box_w / 4) << "\" y2=\"" << num(y_of(to)) << "\" stroke=\"#333\"/>\n";
      }
      // At least 4 px high, so a single run still shows its colour.
      const double y_mid = (y_of(b.q3) + y_of(b.q1)) / 2;
      const double y_top = std::min(y_of(b.q3), y_mid - 2),
                   y_bottom = std::max(y_of(b.q1), y_mid + 2);
      o << "<rect class=\"box\" x=\"" << num(bx) << "\" y=\"" << num(y_top) << "\" width=\""
        << num(box_w) << "\" height=\"" << num(y_bottom - y_top) << "\" fill=\"" << color
        << "\" fill-opacity=\"0.6\" stroke=\"#333\"/>\n";
      o << "<line x1=\"" << num(bx) << "\" y1=\"" << num(y_of(b.median)) << "\" x2=\""
        << num(bx + box_w) << "\" y2=\"" << num(y_of(b.median))
        << "\" stroke=\"black\" stroke-width=\"2\"/>\n";
      for (double x : b.outliers)
        o << "<circle class=\"outlier\" cx=\"" << num(mid) << "\" cy=\"" << num(y_of(x))
          << "\" r=\"2.5\" fill=\"none\" stroke=\"" << color << "\"/>\n";
      o << "</g>\n";
    }
  }
  if (p.groups.empty())
    o << "<text x=\"" << num(left + group_w / 2) << "\" y=\"" << num(top + plot_h / 2)
      << "\" text-anchor=\"middle\" fill=\"#999\">no data</text>\n";
  std::string rest;
  viz::end_clip(rest);
  viz::end_panel(rest, panel);
  o << rest;
  // Below the frame: each box's count, the group names, the legend and the note.
  const std::string small = std::string(viz::kFont) + " font-size=\"10\" fill=\"#555555\"";
  for (std::size_t g = 0; g < p.groups.size(); ++g) {
    const BoxGroup& group = p.groups[g];
    const double cx = left + g * group_w + group_w / 2;
    for (std::size_t s = 0; s < n_series; ++s) {
      const double mid = cx - boxes_w / 2 + s * (box_w + box_gap) + box_w / 2;
      const BoxStats& b = stats[g][s];
      o << viz::text(mid, plot_bottom + 14, b.n ? "n=" + std::to_string(b.n) : kDash,
                     small + " text-anchor=\"middle\"")
        << "\n";
    }
    const auto lines = label_lines(group.label);
    for (std::size_t i = 0; i < lines.size(); ++i)
      o << viz::text(cx, plot_bottom + 32 + 14 * i, lines[i],
                     std::string(viz::kFont) + " class=\"group-label\" text-anchor=\"middle\"" +
                         (i ? " font-size=\"11\"" : " font-size=\"12\""))
        << "\n";
  }
  std::string legend;
  double lx = left;
  for (const auto& s : p.series)
    lx = viz::legend_entry(legend, lx, height - 28, s.color, s.name, false, true);
  o << legend;
  o << viz::text(left, height - 10, p.note, small) << "\n";
  return viz::svg_document(width, height, o.str(), p.title, width / 2 - 7.5 * p.title.size() / 2);
}

}  // namespace mpcmpnet::bench
