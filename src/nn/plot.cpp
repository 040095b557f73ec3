// Torch-free helpers of the trainer: Spearman's rank correlation and the SVG loss curves.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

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

std::string panel(double x0, double y0, double w, double h, const std::string& title,
                  const std::vector<Series>& ss, int epochs) {
  double lo = 1e300, hi = -1e300;
  for (const auto& s : ss)
    for (double v : s.y)
      if (v > 0 && std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  if (lo > hi) lo = 1e-3, hi = 1;
  double llo = std::floor(std::log10(lo)), lhi = std::ceil(std::log10(hi));
  if (lhi <= llo) lhi = llo + 1;
  const double px = x0 + 60, py = y0 + 30, pw = w - 80, ph = h - 80;
  auto X = [&](double e) { return px + (epochs > 1 ? (e - 1) / (epochs - 1) : 0.5) * pw; };
  auto Y = [&](double v) { return py + ph - (std::log10(v) - llo) / (lhi - llo) * ph; };
  char b[512];
  std::string s;
  std::snprintf(b, sizeof b,
                "<text x='%.1f' y='%.1f' font-size='15' text-anchor='middle'>%s</text>\n",
                px + pw / 2, y0 + 18, title.c_str());
  s += b;
  std::snprintf(b, sizeof b,
                "<rect x='%.1f' y='%.1f' width='%.1f' height='%.1f' fill='none' stroke='#444'/>\n",
                px, py, pw, ph);
  s += b;
  for (double e = llo; e <= lhi + 1e-9; e += 1) {
    std::snprintf(b, sizeof b,
                  "<line x1='%.1f' y1='%.1f' x2='%.1f' y2='%.1f' stroke='#ddd'/><text x='%.1f' "
                  "y='%.1f' font-size='11' "
                  "text-anchor='end'>1e%d</text>\n",
                  px, Y(std::pow(10, e)), px + pw, Y(std::pow(10, e)), px - 4,
                  Y(std::pow(10, e)) + 4, static_cast<int>(e));
    s += b;
  }
  std::snprintf(
      b, sizeof b,
      "<text x='%.1f' y='%.1f' font-size='12' text-anchor='middle'>epoch (1..%d)</text>\n",
      px + pw / 2, py + ph + 30, epochs);
  s += b;
  int li = 0;
  for (const auto& se : ss) {
    std::string pts;
    for (std::size_t i = 0; i < se.y.size(); ++i) {
      if (!(se.y[i] > 0) || !std::isfinite(se.y[i])) continue;
      std::snprintf(b, sizeof b, "%.1f,%.1f ", X(static_cast<double>(i + 1)), Y(se.y[i]));
      pts += b;
    }
    std::snprintf(b, sizeof b,
                  "<polyline fill='none' stroke='%s' stroke-width='2'%s points='%s'/>\n",
                  se.color.c_str(), se.dashed ? " stroke-dasharray='6,4'" : "", pts.c_str());
    s += b;
    std::snprintf(b, sizeof b,
                  "<line x1='%.1f' y1='%.1f' x2='%.1f' y2='%.1f' stroke='%s' "
                  "stroke-width='2'%s/><text x='%.1f' y='%.1f' "
                  "font-size='11'>%s</text>\n",
                  px + 8, py + 14 + 15 * li, px + 30, py + 14 + 15 * li, se.color.c_str(),
                  se.dashed ? " stroke-dasharray='6,4'" : "", px + 34, py + 18 + 15 * li,
                  se.name.c_str());
    s += b;
    ++li;
  }
  return s;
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
  std::string s =
      "<svg xmlns='http://www.w3.org/2000/svg' width='1000' height='420' "
      "font-family='sans-serif'>\n"
      "<rect width='100%' height='100%' fill='white'/>\n";
  s += panel(0, 0, 500, 400,
             "generator: MSE on normalised states (" + m.value("system", std::string()) + ")",
             {{"train", "#1f77b4", gt},
              {"validation", "#d62728", gv},
              {"next = current (val)", "#7f7f7f", bc, true},
              {"next = goal (val)", "#2ca02c", bg, true}},
             n);
  s += panel(500, 0, 500, 400, "discriminator: smooth-L1 (scaled time-to-go)",
             {{"train", "#1f77b4", dt}, {"validation", "#d62728", dv}}, n);
  if (!sp.empty()) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "<text x='560' y='412' font-size='12'>validation Spearman (D vs true "
                  "time-to-go), last epoch: %.3f</text>\n",
                  sp.back());
    s += buf;
  }
  s += "</svg>\n";
  return s;
}

}  // namespace mpcmpnet
