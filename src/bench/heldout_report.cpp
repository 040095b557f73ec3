// The held-out suite's report section (include/mpcmpnet/bench/heldout_report.hpp).
#include "mpcmpnet/bench/heldout_report.hpp"

#include "../viz/svg.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <sstream>

namespace mpcmpnet::bench {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string variant_of(const ResultsFolder& f) {
  return std::filesystem::path(f.name).filename().string();
}

double folder_limit(const ResultsFolder& f) {
  if (!f.config.is_object()) return kMissing;
  const Json c = f.config.value("conditions", Json::object());
  const Json t = c.value("time_limit_s", Json());
  return t.is_number() ? t.get<double>() : kMissing;
}

double quantile_sorted(const std::vector<double>& v, double q) {
  if (v.empty()) return kMissing;
  const double pos = q * static_cast<double>(v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(v.size() - 1, lo + 1);
  if (!std::isfinite(v[lo]) || !std::isfinite(v[hi])) return v[hi];
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

std::string num(double x, int digits = 3) {
  if (!std::isfinite(x)) return "–";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, x);
  return b;
}

std::string ratio(double a, double b) {
  if (!std::isfinite(a) || !std::isfinite(b) || b <= 0) return "–";
  char s[64];
  std::snprintf(s, sizeof s, "%.1f×", a / b);
  return s;
}

std::string label(const std::string& variant) {
  static const std::map<std::string, std::string> names = {
      {"mpnet-tree", "MP-Tree"},
      {"mpnet-path", "MP-Path"},
      {"mpnet-path-nod", "MP-Path w/o D"},
      {"mpnet-tree-nolearn", "MP-Tree, no networks"},
      {"mpnet-path-nolearn", "MP-Path, no networks"},
      {"sst", "SST (ours)"},
      {"ompl-sst", "SST (OMPL)"}};
  const bool one = variant.ends_with("@1");
  const std::string base = one ? variant.substr(0, variant.size() - 2) : variant;
  const auto it = names.find(base);
  return (it == names.end() ? base : it->second) + (one ? ", 1 thread" : "");
}

const HeldoutLine* find_line(const std::vector<HeldoutLine>& lines, const std::string& system,
                             const std::string& variant) {
  for (const auto& l : lines)
    if (l.system == system && l.variant == variant) return &l;
  return nullptr;
}

std::string table(const std::vector<std::string>& header,
                  const std::vector<std::vector<std::string>>& rows) {
  std::ostringstream o;
  o << "|";
  for (const auto& h : header) o << " " << h << " |";
  o << "\n|";
  for (std::size_t i = 0; i < header.size(); ++i) o << (i == 0 ? "---|" : "---:|");
  o << "\n";
  for (const auto& r : rows) {
    o << "|";
    for (const auto& c : r) o << " " << c << " |";
    o << "\n";
  }
  return o.str();
}

const std::vector<std::string> kOrder = {
    "mpnet-tree",         "mpnet-path",           "mpnet-path-nod",
    "mpnet-tree-nolearn", "mpnet-path-nolearn",   "sst",
    "ompl-sst",           "mpnet-tree@1",         "mpnet-path@1",
    "mpnet-path-nod@1",   "mpnet-tree-nolearn@1", "mpnet-path-nolearn@1"};

int order_of(const std::string& v) {
  const auto it = std::find(kOrder.begin(), kOrder.end(), v);
  return it == kOrder.end() ? static_cast<int>(kOrder.size())
                            : static_cast<int>(it - kOrder.begin());
}

// Time-to-cost plot: median (line) and quartiles (band) of best cost / reference, time on a
// log axis, the 1.2 × line dashed, a legend on the right.
std::string time_to_cost_svg(const std::string& system, const std::vector<const ResultsFolder*>& fs,
                             double limit) {
  const double t0 = 1e-3, t1 = std::isfinite(limit) && limit > t0 ? limit : 10.0;
  const double y0 = 0.8, y1 = 3.0;
  std::vector<double> times;
  for (int k = 0; k <= 80; ++k) times.push_back(t0 * std::pow(t1 / t0, k / 80.0));
  viz::Panel p;
  p.ox = 60;
  p.oy = 40;
  p.pw = 470;
  p.ph = 330;
  p.ax = viz::Axis{t0, t1, "time (s, log scale)"};
  p.ax.log = true;
  for (double t = t0; t <= t1 * 1.0001; t *= 10) p.ax.fixed.push_back({t, viz::num(t, 3)});
  p.ay = viz::Axis{y0, y1, "best cost / reference"};
  for (double y : {1.0, 1.2, 1.5, 2.0, 2.5, 3.0}) p.ay.fixed.push_back({y, viz::num(y, 1)});
  p.grid = true;
  p.clip_id = "ttc_" + system;
  std::string out;
  viz::begin_panel(out, p);
  viz::add(out, viz::line(p, t0, 1.2, t1, 1.2, "stroke=\"#999999\" stroke-dasharray=\"4 3\""));
  int c = 0;
  for (const ResultsFolder* f : fs) {
    const std::string color = viz::kSeriesColors[c % 10];
    std::vector<std::vector<double>> at(times.size());
    for (const BenchRow& r : f->rows) {
      const auto v = best_cost_ratio_at(r, times);
      for (std::size_t k = 0; k < times.size(); ++k) at[k].push_back(v[k]);
    }
    std::vector<viz::P2> med, lo, hi;
    for (std::size_t k = 0; k < times.size(); ++k) {
      std::sort(at[k].begin(), at[k].end());
      const double m = quantile_sorted(at[k], 0.5), q1 = quantile_sorted(at[k], 0.25),
                   q3 = quantile_sorted(at[k], 0.75);
      if (std::isfinite(m)) med.push_back({times[k], std::clamp(m, y0, y1)});
      if (std::isfinite(q1)) {
        lo.push_back({times[k], std::clamp(q1, y0, y1)});
        hi.push_back({times[k], std::isfinite(q3) ? std::clamp(q3, y0, y1) : y1});
      }
    }
    std::vector<viz::P2> band = lo;
    band.insert(band.end(), hi.rbegin(), hi.rend());
    if (!band.empty())
      viz::add(out, viz::polygon(p, band, "fill=\"" + color + "\" fill-opacity=\"0.12\""));
    if (!med.empty())
      viz::add(out, viz::polyline(p, med, "stroke=\"" + color + "\" stroke-width=\"2\"", "median"));
    ++c;
  }
  viz::end_clip(out);
  viz::end_panel(out, p);
  for (std::size_t k = 0; k < fs.size(); ++k)
    viz::legend_entry(out, p.ox + p.pw + 16, p.oy + 12 + 16 * static_cast<double>(k),
                      viz::kSeriesColors[k % 10], label(variant_of(*fs[k])));
  return viz::svg_document(720, 420, out,
                           system + ": best cost / reference over time (median, quartile band)",
                           p.ox, 22, 14);
}

}  // namespace

std::vector<double> best_cost_ratio_at(const BenchRow& row, const std::vector<double>& times) {
  std::vector<double> out(times.size(), kInf);
  if (!row.success || !(row.reference_cost > 0)) return out;
  for (std::size_t k = 0; k < times.size(); ++k) {
    double best = kInf;
    for (const CostSample& c : row.cost_history)
      if (c.time_s <= times[k]) best = std::min(best, c.cost);
    out[k] = best / row.reference_cost;
  }
  return out;
}

std::vector<HeldoutLine> heldout_lines(const ReportInput& input) {
  std::vector<HeldoutLine> lines;
  for (const ResultsFolder& f : input.folders) {
    if (f.rows.empty()) continue;
    HeldoutLine l;
    l.system = f.rows.front().system;
    l.variant = variant_of(f);
    l.limit_s = folder_limit(f);
    std::vector<double> first, first_cost, to_cost, final_cost;
    for (const BenchRow& r : f.rows) {
      ++l.runs;
      const bool reached = std::isfinite(r.time_to_reference);
      if (r.success) {
        ++l.solved;
        if (std::isfinite(r.time_to_first_solution)) first.push_back(r.time_to_first_solution);
        if (!r.cost_history.empty() && r.reference_cost > 0)
          first_cost.push_back(r.cost_history.front().cost / r.reference_cost);
        if (std::isfinite(r.final_cost) && r.reference_cost > 0)
          final_cost.push_back(r.final_cost / r.reference_cost);
        const double share = learned_share(r.first_solution_stage_time);
        if (std::isfinite(share)) {
          ++l.staged;
          l.learned_half += share >= 0.5;
        }
      }
      if (reached) ++l.reached;
      to_cost.push_back(reached ? r.time_to_reference
                                : (std::isfinite(l.limit_s) ? l.limit_s : r.wall_time));
    }
    l.mean_first = describe(first).mean;
    l.first_cost = describe(first_cost).mean;
    const Stat t = describe(to_cost);
    l.mean_to_cost = t.mean;
    l.median_to_cost = t.median;
    l.final_cost = describe(final_cost).mean;
    lines.push_back(l);
  }
  std::stable_sort(lines.begin(), lines.end(), [](const HeldoutLine& a, const HeldoutLine& b) {
    return a.system != b.system ? a.system < b.system : order_of(a.variant) < order_of(b.variant);
  });
  return lines;
}

Report build_heldout_report(const ReportInput& input, const ReportOptions& options) {
  Report rep;
  const auto lines = heldout_lines(input);
  std::set<std::string> systems;
  for (const auto& l : lines) systems.insert(l.system);
  std::ostringstream md;
  if (!options.title.empty()) md << "# " << options.title << "\n\n";
  md << "## Held-out\n\n";
  md << "Problems no setting was tuned on: the 20 held-out worlds of each system (ids 100–119, "
        "seed 20261219, data/heldout; docs/DATA.md), the problems the expert solved (each "
        "system's count below), seeds 1–2. Every planner runs under the same rule: anytime until "
        "its best cost is within "
        "1.2 × the expert's (the reference), or 10 s. *Time to ≤ 1.2×* counts a run that never "
        "got there at the limit, so where some did not (reached < 100 %) its mean is a lower "
        "bound. *No networks* is the same planner with the same settings and the networks "
        "replaced by uninformed stand-ins (docs/PLANNERS.md, \"Ablations\").\n\n";
  if (input.suite.is_object()) {
    // suite.json keeps one line per invocation.
    const auto joined = [&](const char* key, const std::string& sep) {
      std::string v = input.suite.value(key, std::string("?")), out;
      for (char ch : v) out += ch == '\n' ? sep : std::string(1, ch);
      return out;
    };
    md << "Commands: `" << joined("command", "`, `") << "`; commits " << joined("commit", ", ")
       << "; " << input.suite.value("cpu", std::string("?")) << ", "
       << input.suite.value("cores", 0) << " cores.\n\n";
  }

  for (const std::string& system : systems) {
    md << "### " << system << "\n\n";
    {  // which problems: every planner of a system runs the same ones
      std::set<std::pair<int, int>> problems;
      std::set<int> worlds;
      for (const ResultsFolder& f : input.folders)
        for (const BenchRow& r : f.rows)
          if (r.system == system) {
            problems.insert({r.world, r.problem});
            worlds.insert(r.world);
          }
      std::map<int, int> per_world;
      for (const auto& [w, p] : problems) ++per_world[w];
      int most = 0;
      for (const auto& [w, n] : per_world) most = std::max(most, n);
      md << problems.size() << " problems in " << worlds.size() << " worlds (at most " << most
         << " per world).\n\n";
    }
    const HeldoutLine* sst = find_line(lines, system, "sst");
    std::vector<std::vector<std::string>> rows;
    for (const auto& l : lines) {
      if (l.system != system || l.variant.ends_with("@1")) continue;
      rows.push_back({label(l.variant), std::to_string(l.runs),
                      num(100.0 * l.solved / std::max(1, l.runs), 1) + " %",
                      num(l.mean_first) + " s at " + num(l.first_cost, 2) + "×",
                      num(100.0 * l.reached / std::max(1, l.runs), 1) + " %",
                      num(l.mean_to_cost) + " s (median " + num(l.median_to_cost) + ")",
                      num(l.final_cost, 2) + "×",
                      sst ? ratio(sst->mean_to_cost, l.mean_to_cost) : "–",
                      l.staged > 0 ? num(100.0 * l.learned_half / l.staged, 1) + " %" : "–"});
    }
    md << table({"planner", "runs", "solved", "first solution (mean, cost / ref)", "reached ≤ 1.2×",
                 "time to ≤ 1.2× (mean)", "final cost / ref", "SST's time / this",
                 "first solution ≥ ½ from stages 1–2"},
                rows)
       << "\n";
    // What the networks contribute.
    std::vector<std::vector<std::string>> ab;
    auto row = [&](const char* what, const char* a, const char* b) {
      const HeldoutLine *x = find_line(lines, system, a), *y = find_line(lines, system, b);
      if (!x || !y) return;
      ab.push_back({what, num(x->mean_to_cost) + " s / " + num(y->mean_to_cost) + " s",
                    ratio(y->mean_to_cost, x->mean_to_cost),
                    num(x->final_cost, 2) + "× / " + num(y->final_cost, 2) + "×"});
    };
    row("G + D (MP-Tree against no networks)", "mpnet-tree", "mpnet-tree-nolearn");
    row("G + D (MP-Path against no networks)", "mpnet-path", "mpnet-path-nolearn");
    row("D (MP-Path against MP-Path w/o D)", "mpnet-path", "mpnet-path-nod");
    row("two threads against one (MP-Tree)", "mpnet-tree", "mpnet-tree@1");
    row("two threads against one (MP-Path)", "mpnet-path", "mpnet-path@1");
    if (!ab.empty())
      md << table({"comparison", "time to ≤ 1.2× (this / other)", "other's time / this",
                   "final cost / ref (this / other)"},
                  ab)
         << "\n";
    const HeldoutLine *t = find_line(lines, system, "mpnet-tree"),
                      *tn = find_line(lines, system, "mpnet-tree-nolearn");
    if (t && tn) {
      const double gain = tn->mean_to_cost / t->mean_to_cost;
      md << "**Do the networks pay?** MP-Tree reaches 1.2 × the reference in "
         << num(t->mean_to_cost) << " s on average against " << num(tn->mean_to_cost)
         << " s with its networks off (" << num(gain, 1) << "×): "
         << (gain >= 3    ? "they pay (at least 3×)."
             : gain > 1.1 ? "they help, but less than 3×."
                          : "they do not pay here.")
         << "\n\n";
    }
    std::vector<const ResultsFolder*> fs;
    for (const ResultsFolder& f : input.folders)
      if (!f.rows.empty() && f.rows.front().system == system && !variant_of(f).ends_with("@1"))
        fs.push_back(&f);
    std::stable_sort(fs.begin(), fs.end(), [](const ResultsFolder* a, const ResultsFolder* b) {
      return order_of(variant_of(*a)) < order_of(variant_of(*b));
    });
    double limit = kMissing;
    for (const auto& l : lines)
      if (l.system == system && std::isfinite(l.limit_s))
        limit = std::max(std::isfinite(limit) ? limit : 0.0, l.limit_s);
    if (options.plots && !fs.empty()) {
      const std::string file = "time_to_cost_" + system + ".svg";
      rep.images.push_back({file, time_to_cost_svg(system, fs, limit)});
      md << "![time to cost, " << system << "](" << options.images_link << "/" << file << ")\n\n";
    }
  }
  if (!options.notes_markdown.empty()) md << options.notes_markdown << "\n";
  rep.markdown = md.str();
  return rep;
}

}  // namespace mpcmpnet::bench
