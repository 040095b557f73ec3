// Torch-free helpers of the trainer: Spearman's rank correlation and the SVG loss curves.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "../viz/svg.hpp"
#include "mpcmpnet/nn/train.hpp"

namespace mpcmpnet {

namespace {
std::vector<double> ranks(const std::vector<double>& v) {
  std::vector<std::size_t> idx(v.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return v[a] < v[b]; });
  std::vector<double> r(v.size());
  for (std::size_t i = 0; i < idx.size();) {
    std::size_t j = i;
    while (j + 1 < idx.size() && v[idx[j + 1]] == v[idx[i]]) ++j;
    const double avg = 0.5 * static_cast<double>(i + j);
    for (std::size_t k = i; k <= j; ++k) r[idx[k]] = avg;
    i = j + 1;
  }
  return r;
}
}  // namespace

double spearman(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size() || a.size() < 2) return 0.0;
  const auto ra = ranks(a), rb = ranks(b);
  const double n = static_cast<double>(a.size());
  const double ma = std::accumulate(ra.begin(), ra.end(), 0.0) / n,
               mb = std::accumulate(rb.begin(), rb.end(), 0.0) / n;
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < ra.size(); ++i) {
    sab += (ra[i] - ma) * (rb[i] - mb);
    saa += (ra[i] - ma) * (ra[i] - ma);
    sbb += (rb[i] - mb) * (rb[i] - mb);
  }
  return saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : 0.0;
}

namespace {

struct Series {
  std::string name, color;
  std::vector<double> y;
  bool dashed = false;
};

// One panel: epochs across, the losses on a log axis, a legend in the top left corner.
std::string loss_panel(double x0, double y0, double w, double h, const std::string& title,
                       const std::string& y_label, const std::vector<Series>& ss, int epochs,
                       const std::string& clip_id) {
  double lo = INFINITY, hi = -INFINITY;
  for (const auto& s : ss)
    for (double v : s.y)
      if (v > 0 && std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  if (!(lo <= hi)) lo = 1e-3, hi = 1;
  viz::Panel p;
  p.ox = x0 + viz::kMarginL;
  p.oy = y0 + viz::kMarginT + 10;
  p.pw = w - viz::kMarginL - viz::kMarginR;
  p.ph = h - viz::kMarginT - viz::kMarginB - 10;
  p.ax = epochs > 1 ? viz::padded_linear_axis(1, epochs, "epoch") : viz::Axis{0.5, 1.5, "epoch"};
  p.ay = viz::log_axis(lo, hi, y_label);
  p.title = title;
  p.grid = true;
  p.clip_id = clip_id;
  std::string out;
  viz::begin_panel(out, p);
  for (const auto& se : ss) {
    std::vector<viz::P2> pts;
    for (std::size_t i = 0; i < se.y.size(); ++i)
      if (se.y[i] > 0 && std::isfinite(se.y[i]))
        pts.push_back({static_cast<double>(i + 1), se.y[i]});
    viz::add(out, viz::polyline(p, pts,
                                "stroke=\"" + se.color + "\" stroke-width=\"2\"" +
                                    (se.dashed ? " stroke-dasharray=\"6,4\"" : "")));
  }
  viz::end_clip(out);
  double ly = p.oy + 16;
  for (const auto& se : ss) {
    viz::legend_entry(out, p.ox + 8, ly, se.color, se.name, se.dashed);
    ly += 15;
  }
  viz::end_panel(out, p);
  return out;
}

}  // namespace

std::string loss_curve_svg(const Json& m) {
  std::vector<double> gt, gv, dt, dv, bc, bg, sp;
  const Json& ep = m.at("epochs");
  for (const Json& e : ep) {
    gt.push_back(e.value("g_train", 0.0));
    gv.push_back(e.value("g_val", 0.0));
    dt.push_back(e.value("d_train", 0.0));
    dv.push_back(e.value("d_val", 0.0));
    sp.push_back(e.value("d_val_spearman", 0.0));
  }
  const int n = static_cast<int>(ep.size());
  const Json b = m.value("baselines", Json::object());
  bc.assign(static_cast<std::size_t>(n), b.value("g_val_next_equals_current", 0.0));
  bg.assign(static_cast<std::size_t>(n), b.value("g_val_next_equals_goal", 0.0));
  const char* const* c = viz::kSeriesColors;
  std::string body =
      loss_panel(0, 20, 500, 400, "generator (" + m.value("system", std::string()) + ")",
                 "MSE on normalised states",
                 {{"train", c[0], gt},
                  {"validation", c[5], gv},
                  {"next = current (val)", c[6], bc, true},
                  {"next = goal (val)", c[2], bg, true}},
                 n, "loss_g");
  body += loss_panel(500, 20, 500, 400, "discriminator", "smooth-L1, scaled time-to-go",
                     {{"train", c[0], dt}, {"validation", c[5], dv}}, n, "loss_d");
  if (!sp.empty())
    viz::add(body, viz::text(560, 438,
                             "validation Spearman (D against the true time-to-go), last epoch: " +
                                 viz::num(sp.back(), 3),
                             std::string(viz::kFont) + " font-size=\"12\""));
  return viz::svg_document(1000, 450, body, "Training losses", 12, 20);
}

}  // namespace mpcmpnet
