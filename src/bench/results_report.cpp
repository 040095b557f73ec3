// `mpcmpnet report`: results folders → markdown tables in the paper's layout, with box plots
// (results_plots.cpp) and example plans (docs/BENCHMARKS.md, "Reports"). Reading the folders:
// results_load.cpp.
#include "mpcmpnet/bench/results_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <sstream>

#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/plan/plan.hpp"
#include "mpcmpnet/systems/registry.hpp"
#include "mpcmpnet/viz/render.hpp"
#include "report_format.hpp"

namespace mpcmpnet::bench {

namespace fs = std::filesystem;

// ---- numbers and markdown ----------------------------------------------------------------------
namespace {

std::string mean_pm_std(const Stat& s) {
  if (s.n == 0) return kDash;
  return fmt_num(s.mean) + " ± " + fmt_num(s.std);
}

std::string fraction(int k, int n) {
  if (n == 0) return kDash;
  const double pct = 100.0 * k / n;
  // Whole percents, but never "100 %" for 249/250 nor "0 %" for 1/300.
  const bool rounds_to_end = (k != n && pct > 99.5) || (k != 0 && pct < 0.5);
  const double shown = rounds_to_end ? std::clamp(pct, 0.1, 99.9) : pct;
  char buf[64];
  std::snprintf(buf, sizeof buf, "%d/%d = %.*f %%", k, n, rounds_to_end ? 1 : 0, shown);
  return buf;
}

// "seen (unseen)"; one dash when both are missing.
std::string seen_unseen(const std::string& seen, const std::string& unseen) {
  if (seen == kDash && unseen == kDash) return kDash;
  return seen + " (" + unseen + ")";
}

std::string md_cell(std::string s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += '\\';
    if (c == '\n') c = ' ';
    out += c;
  }
  return out;
}

std::string md_table(const std::vector<std::string>& header,
                     const std::vector<std::vector<std::string>>& rows) {
  std::ostringstream o;
  o << "|";
  for (const auto& h : header) o << " " << md_cell(h) << " |";
  o << "\n|";
  for (std::size_t i = 0; i < header.size(); ++i) o << "---|";
  o << "\n";
  for (const auto& r : rows) {
    o << "|";
    for (const auto& c : r) o << " " << md_cell(c) << " |";
    o << "\n";
  }
  return o.str();
}

std::string json_text(const Json& j) {
  return j.is_string() ? j.get<std::string>() : j.dump();
}

// ---- labels and orders -------------------------------------------------------------------------
// A results folder may name a system this build does not have: its name stands as it is, and
// it has no study factor.
std::string label_of(const std::string& system) {
  return is_known_system(system) ? system_label(system) : system;
}
std::optional<double> study_factor(const std::string& system) {
  if (!is_known_system(system)) return std::nullopt;
  return default_reference_factor(system);
}

// The columns of the study's tables (kPaperTable* below), in its order.
const std::vector<std::string> kPaperSystems = [] {
  std::vector<std::string> v;
  for (const std::string& s : systems_in_study_order())
    if (benchmark_protocol(s).study_table_column >= 0) v.push_back(s);
  return v;
}();
const std::vector<std::string> kKnownPlanners = {"mpnet-path", "mpnet-tree", "mpnet-path-nod",
                                                 "sst",        "ompl-sst",   "ompl-rrt"};
// Rows Table I always shows (the paper's methods), with dashes where there is no data.
const std::vector<std::string> kCorePlanners = {"mpnet-path", "mpnet-tree", "sst"};

std::string planner_label(const std::string& planner) {
  static const std::map<std::string, std::string> labels = {{"mpnet-path", "MP-Path"},
                                                            {"mpnet-tree", "MP-Tree"},
                                                            {"mpnet-path-nod", "MP-Path w/o D"},
                                                            {"sst", "SST"},
                                                            {"ompl-sst", "OMPL SST"},
                                                            {"ompl-rrt", "OMPL RRT"}};
  const auto it = labels.find(planner);
  return it == labels.end() ? planner : it->second;
}

// Planners whose paper time is the time to reach factor × the expert cost.
bool is_anytime_baseline(const std::string& planner) {
  return planner == "sst" || planner == "ompl-sst";
}

// The rows of the study's Table I (its cells: each system's kBenchmark.study_times).
struct PaperRow {
  const char* method;
  const char* StudyTimes::*cell;
};
constexpr PaperRow kPaperTableI[] = {
    {"MP-Path", &StudyTimes::mpnet_path},
    {"MP-Tree", &StudyTimes::mpnet_tree},
    {"SST (to ≤1.2× expert)", &StudyTimes::sst},
    {"MP-Path w/o D", &StudyTimes::mpnet_path_nod},
};
// The study's published cell of `row` for `system`, or a dash.
std::string paper_cell(const PaperRow& row, const std::string& system) {
  if (!is_known_system(system)) return kDash;
  const char* c = benchmark_protocol(system).study_times.*row.cell;
  return c ? c : kDash;
}
constexpr const char* kPaperSuccess = "MP-Tree 90–100 %, MP-Path 85–95 %";
constexpr const char* kPaperHardware = "GTX 1080 + i7×8";

std::string paper_seen_time(const std::string& planner, const std::string& system) {
  const char* method = planner == "mpnet-path"       ? "MP-Path"
                       : planner == "mpnet-path-nod" ? "MP-Path w/o D"
                                                     : "";
  for (const auto& row : kPaperTableI)
    if (std::string(row.method) == method) {
      const std::string cell = paper_cell(row, system);
      return cell.substr(0, cell.find(" ("));
    }
  return kDash;
}

// ---- the rows, indexed -------------------------------------------------------------------------
enum class Split { kSeen, kUnseen };
bool in_split(const BenchRow& r, Split s) {
  return (r.world >= 10) == (s == Split::kUnseen);
}

enum class TimeMetric { kFirstSolution, kToReference };

struct Method {
  std::string planner;
  TimeMetric metric = TimeMetric::kFirstSolution;
  std::string label;
};

struct TimeSample {
  int runs = 0, successes = 0;
  std::vector<double> times;  // over successes
};

struct Data {
  const ReportInput* input = nullptr;
  std::vector<const BenchRow*> rows;
  std::map<const BenchRow*, const ResultsFolder*> folder_of;
  std::vector<std::string> systems;                       // paper order, then others sorted
  std::vector<std::string> planners;                      // known order, then others sorted
  std::set<std::pair<std::string, std::string>> present;  // (system, planner) with rows

  bool has(const std::string& system, const std::string& planner) const {
    return present.count({system, planner}) > 0;
  }
  template <class Fn>
  void each(const std::string& planner, const std::string& system, Fn fn) const {
    for (const BenchRow* r : rows)
      if (r->planner == planner && r->system == system) fn(*r);
  }
};

Data index_rows(const ReportInput& in) {
  Data d;
  d.input = &in;
  std::set<std::string> systems, planners;
  for (const auto& f : in.folders)
    for (const auto& r : f.rows) {
      d.rows.push_back(&r);
      d.folder_of[&r] = &f;
      systems.insert(r.system);
      planners.insert(r.planner);
      d.present.insert({r.system, r.planner});
    }
  d.systems = kPaperSystems;
  for (const auto& s : systems)
    if (std::find(kPaperSystems.begin(), kPaperSystems.end(), s) == kPaperSystems.end())
      d.systems.push_back(s);
  for (const auto& p : kKnownPlanners)
    if (planners.count(p)) d.planners.push_back(p);
  for (const auto& p : planners)
    if (std::find(kKnownPlanners.begin(), kKnownPlanners.end(), p) == kKnownPlanners.end())
      d.planners.push_back(p);
  return d;
}

TimeSample time_sample(const Data& d, const Method& m, const std::string& system, Split split) {
  TimeSample s;
  d.each(m.planner, system, [&](const BenchRow& r) {
    if (!in_split(r, split)) return;
    if (m.metric == TimeMetric::kToReference) {
      // Only a run with an expert cost can reach (or miss) the reference.
      if (!std::isfinite(r.reference_cost)) return;
      ++s.runs;
      if (std::isfinite(r.time_to_reference)) {
        ++s.successes;
        s.times.push_back(r.time_to_reference);
      }
    } else {
      ++s.runs;
      if (r.success) {
        ++s.successes;
        if (std::isfinite(r.time_to_first_solution)) s.times.push_back(r.time_to_first_solution);
      }
    }
  });
  return s;
}

std::vector<double> costs(const Data& d, const std::string& planner, const std::string& system,
                          Split split) {
  std::vector<double> v;
  d.each(planner, system, [&](const BenchRow& r) {
    if (in_split(r, split) && r.success && std::isfinite(r.final_cost)) v.push_back(r.final_cost);
  });
  return v;
}

std::vector<double> cost_ratios(const Data& d, const std::string& planner,
                                const std::string& system, Split split) {
  std::vector<double> v;
  d.each(planner, system, [&](const BenchRow& r) {
    if (in_split(r, split) && r.success && std::isfinite(r.final_cost) &&
        std::isfinite(r.reference_cost) && r.reference_cost > 0)
      v.push_back(r.final_cost / r.reference_cost);
  });
  return v;
}

// The reference factor a folder used for a system: config.json's "spec" or a number.
std::optional<double> reference_factor(const ResultsFolder& f, const std::string& system) {
  if (!f.config.is_object() || !f.config.contains("conditions")) return std::nullopt;
  const Json& c = f.config["conditions"];
  if (!c.contains("reference_factor")) return std::nullopt;
  const Json& rf = c["reference_factor"];
  if (rf.is_number()) return rf.get<double>();
  if (rf.is_string() && rf.get<std::string>() == "spec") return study_factor(system);
  return std::nullopt;
}

std::string condition_text(const ResultsFolder& f, const char* key) {
  if (!f.config.is_object() || !f.config.contains("conditions") ||
      !f.config["conditions"].contains(key))
    return "?";
  return json_text(f.config["conditions"][key]);
}

// Folders (name → factor per system) behind the to-reference rows.
struct ReferenceInfo {
  std::map<std::string, std::set<std::string>> factors_by_system;  // "1.2", "?"
  bool all_spec = true;
  std::set<std::string> first_solution_folders;
};

std::string factor_text(double f) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", f);
  return buf;
}

ReferenceInfo reference_info(const Data& d) {
  ReferenceInfo info;
  std::set<std::pair<const ResultsFolder*, std::string>> seen;
  for (const BenchRow* r : d.rows) {
    if (!is_anytime_baseline(r->planner)) continue;
    const ResultsFolder* f = d.folder_of.at(r);
    if (!seen.insert({f, r->system}).second) continue;
    const auto factor = reference_factor(*f, r->system);
    info.factors_by_system[r->system].insert(factor ? factor_text(*factor) : "?");
    const auto study = study_factor(r->system);
    if (!factor || !study || std::fabs(*factor - *study) > 1e-12) info.all_spec = false;
    if (condition_text(*f, "mode") == "first-solution") info.first_solution_folders.insert(f->name);
  }
  return info;
}

// The paper's planners always (dashes where there is no data), then whatever else has rows, in
// the known order, unknown planners last.
std::vector<std::string> report_planners(const Data& d) {
  std::vector<std::string> planners = kCorePlanners;
  for (const auto& p : d.planners)
    if (std::find(planners.begin(), planners.end(), p) == planners.end()) planners.push_back(p);
  auto rank = [](const std::string& p) {
    return std::find(kKnownPlanners.begin(), kKnownPlanners.end(), p) - kKnownPlanners.begin();
  };
  std::stable_sort(planners.begin(), planners.end(),
                   [&](const std::string& a, const std::string& b) { return rank(a) < rank(b); });
  return planners;
}

// Table I's rows: SST and OMPL SST twice (to the reference, and to the first solution).
std::vector<Method> table_methods(const Data& d, const ReferenceInfo& ref) {
  const std::vector<std::string> planners = report_planners(d);
  const std::string to_ref = ref.all_spec ? " (to ≤1.2× expert)" : " (to reference)";
  std::vector<Method> out;
  for (const auto& p : planners) {
    if (is_anytime_baseline(p)) {
      out.push_back({p, TimeMetric::kToReference, planner_label(p) + to_ref});
      out.push_back({p, TimeMetric::kFirstSolution, planner_label(p) + " (first solution)"});
    } else {
      out.push_back({p, TimeMetric::kFirstSolution, planner_label(p)});
    }
  }
  return out;
}

std::vector<std::string> system_header(const Data& d, const std::string& first) {
  std::vector<std::string> h = {first};
  for (const auto& s : d.systems) h.push_back(label_of(s));
  return h;
}

// ---- sections ----------------------------------------------------------------------------------
// A suite that ran in several invocations records one commit per line: list them on one line.
std::string one_line(std::string text) {
  std::string out;
  for (char c : text) {
    if (c == '\n') {
      out += ", ";
    } else {
      out += c;
    }
  }
  while (out.size() >= 2 && out.compare(out.size() - 2, 2, ", ") == 0) out.resize(out.size() - 2);
  return out;
}

std::string setup_section(const Data& d) {
  const ReportInput& in = *d.input;
  std::ostringstream o;
  o << "## Setup\n\n";
  o << "- Results: `" << in.dir << "`, " << d.rows.size() << " runs in " << in.folders.size()
    << " folder(s).\n";
  if (in.suite.is_object()) {
    const Json& s = in.suite;
    static const std::vector<std::pair<std::string, std::string>> known = {
        {"suite", "Suite"},
        {"commit", "Commit"},
        {"date", "Date"},
        {"host", "Host"},
        {"cpu", "CPU"},
        {"cores", "Cores"},
        {"jobs", "Jobs (concurrent runs)"}};
    for (const auto& [key, label] : known)
      if (s.contains(key)) o << "- " << label << ": " << one_line(json_text(s[key])) << "\n";
    for (const auto& item : s.items()) {
      const std::string& key = item.key();
      const Json& value = item.value();
      const bool shown =
          std::any_of(known.begin(), known.end(), [&](const auto& k) { return k.first == key; });
      if (shown || key == "command" || key == "commands" || key == "parts" || key == "skipped")
        continue;
      o << "- " << key << ": " << one_line(json_text(value)) << "\n";
    }
    if (s.contains("skipped") && s["skipped"].is_array() && !s["skipped"].empty()) {
      o << "- Skipped by the suite: ";
      for (std::size_t i = 0; i < s["skipped"].size(); ++i)
        o << (i ? "; " : "") << json_text(s["skipped"][i]);
      o << ".\n";
    }
    std::vector<std::string> commands;
    if (s.contains("command")) commands.push_back(json_text(s["command"]));
    if (s.contains("commands") && s["commands"].is_array())
      for (const auto& c : s["commands"]) commands.push_back(json_text(c));
    if (!commands.empty()) {
      o << "\nCommand" << (commands.size() > 1 ? "s" : "") << ":\n\n```\n";
      for (const auto& c : commands) o << c << "\n";
      o << "```\n";
    }
  } else {
    o << "- No suite.json: hardware, commit and command are not recorded.\n";
  }

  o << "\nConditions per results folder (config.json):\n\n";
  std::vector<std::vector<std::string>> rows;
  for (const auto& f : in.folders) {
    std::set<std::string> systems, planners;
    for (const auto& r : f.rows) {
      systems.insert(r.system);
      planners.insert(r.planner);
    }
    auto join = [](const std::set<std::string>& v) {
      std::string s;
      for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
      return s.empty() ? std::string(kDash) : s;
    };
    std::string stop = condition_text(f, "stop_at_reference");
    rows.push_back({"`" + f.name + "`", std::to_string(f.rows.size()), join(systems),
                    join(planners), condition_text(f, "mode"), condition_text(f, "time_limit_s"),
                    condition_text(f, "reference_factor"), stop, condition_text(f, "problems")});
  }
  o << md_table({"folder", "runs", "systems", "planners", "mode", "time limit s",
                 "reference factor", "stop at reference", "problems"},
                rows);

  o << "\nSeen worlds: ids 0–9; unseen: ids ≥ 10. Times and costs in seconds; mean ± std (sample "
       "standard deviation) over successful runs; – = no data.\n";
  std::map<std::string, int> keys;
  for (const BenchRow* r : d.rows) ++keys[r->key()];
  int repeated = 0;
  for (const auto& [k, n] : keys)
    if (n > 1) ++repeated;
  if (repeated)
    o << "\nNote: " << repeated
      << " run key(s) (system/planner/world/problem/seed) appear in more than one folder; every "
         "copy is counted.\n";
  for (const auto& f : in.folders)
    if (f.dropped_torn_line)
      o << "\nNote: `" << f.name << "/rows.jsonl` ends in an incomplete line (a bench still "
        << "running or interrupted); it was skipped.\n";
  return o.str();
}

std::string table_one_section(const Data& d, const std::vector<Method>& methods,
                              const ReferenceInfo& ref) {
  std::ostringstream o;
  o << "## Table I: planning time\n\n";
  o << "Planning time in seconds, mean ± std over successful runs on seen worlds (unseen worlds in "
       "parentheses). MPC-MPNet planners (MP-*) and \"first solution\" rows: time to the first "
       "solution. \"to ≤ k× expert\" rows (the paper's SST time): time until the solution cost "
       "first "
       "drops to ≤ k × the expert (reference) cost; success there means reaching it, over runs "
       "with an "
       "expert cost.\n\n";
  std::vector<std::vector<std::string>> means, medians, success, within;
  // Solved by this time: the success bar the learned planners are held to (≥ 95 % within 10 s),
  // whatever a part's own time limit was.
  constexpr double kWithinS = 10.0;
  auto within_fraction = [&](const TimeSample& t) {
    const auto k =
        std::count_if(t.times.begin(), t.times.end(), [&](double x) { return x <= kWithinS; });
    return fraction(static_cast<int>(k), t.runs);
  };
  for (const auto& m : methods) {
    std::vector<std::string> mr = {m.label}, dr = {m.label}, sr = {m.label}, wr = {m.label};
    for (const auto& sys : d.systems) {
      const TimeSample seen = time_sample(d, m, sys, Split::kSeen);
      const TimeSample unseen = time_sample(d, m, sys, Split::kUnseen);
      const Stat a = describe(seen.times), b = describe(unseen.times);
      mr.push_back(seen_unseen(mean_pm_std(a), mean_pm_std(b)));
      dr.push_back(seen_unseen(fmt_num(a.median), fmt_num(b.median)));
      sr.push_back(seen_unseen(fraction(seen.successes, seen.runs),
                               fraction(unseen.successes, unseen.runs)));
      wr.push_back(seen_unseen(within_fraction(seen), within_fraction(unseen)));
    }
    means.push_back(mr);
    medians.push_back(dr);
    success.push_back(sr);
    within.push_back(wr);
  }
  o << md_table(system_header(d, "method"), means);
  if (!ref.factors_by_system.empty()) {
    o << "\nReference factor k (config.json `reference_factor`):";
    bool first = true;
    for (const auto& sys : d.systems) {
      const auto it = ref.factors_by_system.find(sys);
      if (it == ref.factors_by_system.end()) continue;
      std::string f;
      for (const auto& x : it->second) f += (f.empty() ? "" : "/") + x;
      o << (first ? " " : ", ") << label_of(sys) << " " << f << "×";
      first = false;
    }
    o << ".\n";
  }
  if (!ref.first_solution_folders.empty()) {
    o << "\nCaution: ";
    bool first = true;
    for (const auto& f : ref.first_solution_folders) {
      o << (first ? "" : ", ") << "`" << f << "`";
      first = false;
    }
    o << " ran SST in first-solution mode, where a run records a time to reference only when its "
         "first "
         "solution already meets it; the \"to reference\" rows there understate what SST reaches "
         "when "
         "run on (`bench --anytime --stop-at-reference`).\n";
  }
  o << "\nMedian planning time (s) over successful runs, seen (unseen):\n\n";
  o << md_table(system_header(d, "method"), medians);
  o << "\nSuccess rate, seen (unseen):\n\n";
  o << md_table(system_header(d, "method"), success);
  o << "\nSolved within " << static_cast<int>(kWithinS)
    << " s (first solution, or the \"to ≤ k× expert\" time), seen (unseen):\n\n";
  o << md_table(system_header(d, "method"), within);

  o << "\nTable I as published, paper (" << kPaperHardware << "): mean ± std s, seen (unseen):\n\n";
  std::vector<std::vector<std::string>> paper;
  for (const auto& row : kPaperTableI) {
    std::vector<std::string> r = {std::string(row.method) + " — paper"};
    for (const auto& sys : d.systems) r.push_back(paper_cell(row, sys));
    paper.push_back(r);
  }
  o << md_table(system_header(d, "method"), paper);
  o << "\nPaper success rates: " << kPaperSuccess << ".\n";
  return o.str();
}

std::string table_two_section(const Data& d) {
  std::ostringstream o;
  o << "## Table II: discriminator ablation (seen worlds)\n\n";
  o << "MP-Path with and without the discriminator (MP-Path w/o D), seen worlds: planning time "
       "(time to first solution) mean ± std and median over successes, success rate, mean path "
       "cost "
       "over successes; the paper's time ("
    << kPaperHardware << ") alongside.\n\n";
  std::vector<std::vector<std::string>> rows;
  for (const auto& sys : d.systems) {
    for (const std::string planner : {"mpnet-path", "mpnet-path-nod"}) {
      const Method m{planner, TimeMetric::kFirstSolution, planner_label(planner)};
      const TimeSample t = time_sample(d, m, sys, Split::kSeen);
      const Stat s = describe(t.times);
      const Stat c = describe(costs(d, planner, sys, Split::kSeen));
      rows.push_back({label_of(sys), m.label, mean_pm_std(s), fmt_num(s.median),
                      fraction(t.successes, t.runs), fmt_num(c.mean),
                      paper_seen_time(planner, sys)});
    }
  }
  o << md_table({"system", "method", "time s", "median s", "success", "mean cost s",
                 std::string("paper time s (") + kPaperHardware + ")"},
                rows);
  return o.str();
}

std::string cost_section(const Data& d) {
  std::ostringstream o;
  o << "## Path cost\n\n";
  o << "Final path cost (s, sum of segment durations) of successful runs, mean ± std, seen "
       "(unseen). "
       "SST's final cost is the cost when its run ended (at the reference in stop-at-reference "
       "mode).\n\n";
  std::vector<std::vector<std::string>> cost_rows, ratio_rows;
  for (const auto& p : report_planners(d)) {
    std::vector<std::string> cr = {planner_label(p)}, rr = {planner_label(p)};
    for (const auto& sys : d.systems) {
      cr.push_back(seen_unseen(mean_pm_std(describe(costs(d, p, sys, Split::kSeen))),
                               mean_pm_std(describe(costs(d, p, sys, Split::kUnseen)))));
      auto ratio = [&](Split split) {
        const Stat s = describe(cost_ratios(d, p, sys, split));
        if (s.n == 0) return std::string(kDash);
        char buf[48];
        std::snprintf(buf, sizeof buf, "%.2f×", s.mean);
        return std::string(buf);
      };
      rr.push_back(seen_unseen(ratio(Split::kSeen), ratio(Split::kUnseen)));
    }
    cost_rows.push_back(cr);
    ratio_rows.push_back(rr);
  }
  o << md_table(system_header(d, "method"), cost_rows);
  o << "\nMean ratio final cost / expert cost over successful runs with an expert cost, seen "
       "(unseen):\n\n";
  o << md_table(system_header(d, "method"), ratio_rows);
  return o.str();
}

const std::vector<BoxSeries> kSplitSeries = {{"seen worlds", "#4c72b0"},
                                             {"unseen worlds", "#dd8452"}};

std::string plots_section(const Data& d, const std::vector<Method>& methods,
                          const ReportOptions& opt, std::vector<ReportImage>& images) {
  std::ostringstream o;
  o << "## Box plots\n\n";
  o << "Per system: planning time (log scale; the Table I metric of each method) and path cost of "
       "successful runs; boxes span the quartiles, the bar is the median, whiskers reach the "
       "furthest "
       "run within 1.5 IQR, circles are the runs beyond; n = successful runs.\n\n";
  for (const auto& sys : d.systems) {
    BoxPlot time_plot, cost_plot;
    time_plot.title = label_of(sys) + ": planning time";
    time_plot.y_label = "time (s)";
    time_plot.log_y = true;
    time_plot.series = kSplitSeries;
    time_plot.note = "whiskers 1.5 IQR · circles: outliers · n: successful runs";
    cost_plot.title = label_of(sys) + ": path cost";
    cost_plot.y_label = "path cost (s)";
    cost_plot.series = kSplitSeries;
    cost_plot.note = time_plot.note;
    for (const auto& m : methods) {
      BoxGroup g{m.label,
                 {time_sample(d, m, sys, Split::kSeen).times,
                  time_sample(d, m, sys, Split::kUnseen).times}};
      // A method without one timed run (e.g. no expert costs for "to reference") only in the
      // tables.
      if (!g.values[0].empty() || !g.values[1].empty()) time_plot.groups.push_back(std::move(g));
    }
    for (const auto& p : d.planners) {
      if (!d.has(sys, p)) continue;
      cost_plot.groups.push_back(
          {planner_label(p), {costs(d, p, sys, Split::kSeen), costs(d, p, sys, Split::kUnseen)}});
    }
    if (time_plot.groups.empty() && cost_plot.groups.empty()) continue;
    o << "### " << label_of(sys) << "\n\n";
    const std::string time_file = "time_" + sys + ".svg", cost_file = "cost_" + sys + ".svg";
    images.push_back({time_file, box_plot_svg(time_plot)});
    images.push_back({cost_file, box_plot_svg(cost_plot)});
    o << "![" << time_plot.title << "](" << opt.images_link << "/" << time_file << ")\n";
    o << "![" << cost_plot.title << "](" << opt.images_link << "/" << cost_file << ")\n\n";
  }
  return o.str();
}

struct PlanCandidate {
  std::string path, folder, system, planner;
  int world = -1, problem = -1;
  long long seed = -1;
  bool solved = false;
};

int planner_preference(const std::string& planner) {
  static const std::vector<std::string> order = {"mpnet-tree", "mpnet-path", "mpnet-path-nod",
                                                 "sst", "ompl-sst"};
  const auto it = std::find(order.begin(), order.end(), planner);
  return static_cast<int>(it - order.begin());
}

std::string examples_section(const Data& d, const ReportOptions& opt,
                             std::vector<ReportImage>& images, std::vector<std::string>& warnings) {
  std::ostringstream o;
  o << "## Example plans\n\n";
  // Bench names plans <system>_<planner>_wWW_pPPPPP_sS.json; system and planner come from the file.
  static const std::regex ids(R"(_w(\d+)_p(\d+)_s(\d+)\.json$)");
  std::map<std::string, std::vector<PlanCandidate>> by_system;
  std::size_t plan_files = 0;
  for (const auto& f : d.input->folders)
    for (const auto& path : f.plan_files) {
      ++plan_files;
      PlanCandidate c;
      c.path = path;
      c.folder = f.name;
      try {
        const Json j = read_json_file(path);
        c.system = j.value("system", std::string());
        c.solved = j.value("solved", false);
        if (j.contains("stats") && j["stats"].is_object())
          c.planner = j["stats"].value("planner", std::string());
      } catch (const std::exception& e) {
        warnings.push_back(std::string("skipped plan: ") + e.what());
        continue;
      }
      std::smatch m;
      const std::string file = fs::path(path).filename().string();
      if (std::regex_search(file, m, ids)) {
        c.world = std::stoi(m[1]);
        c.problem = std::stoi(m[2]);
        c.seed = std::stoll(m[3]);
      }
      if (!c.system.empty()) by_system[c.system].push_back(c);
    }
  if (plan_files == 0) {
    o << "No results folder has plans/*.json (`mpcmpnet bench --save-plans N` writes them).\n";
    return o.str();
  }
  for (const auto& sys : d.systems) {
    auto it = by_system.find(sys);
    if (it == by_system.end()) continue;
    auto& cands = it->second;
    // Solved first, then MP-Tree, then the lowest world / problem / seed.
    std::sort(cands.begin(), cands.end(), [](const PlanCandidate& a, const PlanCandidate& b) {
      auto key = [](const PlanCandidate& c) {
        return std::make_tuple(!c.solved, planner_preference(c.planner), c.world < 0, c.world,
                               c.problem, c.seed, c.path);
      };
      return key(a) < key(b);
    });
    for (const auto& c : cands) {
      try {
        const Plan plan = load_plan(c.path);
        if (!plan.world) fail(c.path, "the plan's world could not be loaded");
        RenderOptions ro;
        ro.title = label_of(sys) + ": " + planner_label(c.planner) +
                   (c.world >= 0 ? ", world " + std::to_string(c.world) : "") +
                   (c.problem >= 0 ? ", problem " + std::to_string(c.problem) : "");
        const std::string file = "plan_" + sys + ".svg";
        images.push_back({file, render_svg(*plan.world, &plan, ro)});
        o << "### " << label_of(sys) << "\n\n";
        o << "![" << ro.title << "](" << opt.images_link << "/" << file << ")\n\n";
        o << planner_label(c.planner);
        if (c.world >= 0) o << ", world " << c.world << (c.world >= 10 ? " (unseen)" : " (seen)");
        if (c.problem >= 0) o << ", problem " << c.problem;
        if (c.seed >= 0) o << ", seed " << c.seed;
        o << ", cost " << fmt_num(plan.cost) << " s, " << plan.segments.size() << " segments (`"
          << c.folder << "/plans/" << fs::path(c.path).filename().string() << "`).\n\n";
        break;
      } catch (const std::exception& e) {
        warnings.push_back(std::string("could not render a plan: ") + e.what());
      }
    }
  }
  return o.str();
}

// Plans that carry their search tree (`plan --save-tree`), found in DIR/trees/*.json: each drawn
// with its tree, in file-name order.
std::string trees_section(const Data& d, const ReportOptions& opt, std::vector<ReportImage>& images,
                          std::vector<std::string>& warnings) {
  const fs::path dir = fs::path(d.input->dir) / "trees";
  if (!fs::is_directory(dir)) return "";
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".json") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  std::ostringstream o;
  o << "## Search trees\n\n";
  o << "Plans written with `mpcmpnet plan --save-tree` (" << dir.filename().string()
    << "/*.json), drawn with `mpcmpnet render --tree`: every node of the planner's final tree "
       "and its edges, under the plan.\n\n";
  for (const auto& f : files) {
    try {
      const Plan plan = load_plan(f.string());
      if (!plan.tree) fail(f.string(), "the plan carries no search tree");
      RenderOptions ro;
      ro.tree = true;
      ro.title =
          label_of(plan.system) + ": " + planner_label(plan.stats.planner) + " and its search tree";
      const std::string file = "tree_" + f.stem().string() + ".svg";
      images.push_back({file, render_svg(*plan.world, &plan, ro)});
      o << "![" << ro.title << "](" << opt.images_link << "/" << file << ")\n\n";
      o << planner_label(plan.stats.planner) << ", seed " << plan.stats.seed << ", "
        << plan.stats.iterations << " iterations, " << plan.tree->nodes.size()
        << " nodes in the final tree, "
        << (plan.solved ? "cost " + fmt_num(plan.cost) + " s" : std::string("not solved"))
        << " (`trees/" << f.filename().string() << "`).\n\n";
    } catch (const std::exception& e) {
      warnings.push_back(std::string("could not render a tree: ") + e.what());
    }
  }
  return o.str();
}

}  // namespace

Report build_report(const ReportInput& input, const ReportOptions& options) {
  const Data d = index_rows(input);
  const ReferenceInfo ref = reference_info(d);
  const std::vector<Method> methods = table_methods(d, ref);
  Report report;
  for (const auto& f : input.folders)
    if (f.dropped_torn_line)
      report.warnings.push_back(f.path + "/rows.jsonl: skipped an incomplete last line");
  std::ostringstream o;
  o << "# " << options.title << "\n\n";
  o << "Made by `mpcmpnet report " << input.dir
    << "` from the bench results folders under it "
       "(docs/BENCHMARKS.md); the paper's figures are its Tables I and II.\n\n";
  o << setup_section(d) << "\n";
  if (!options.notes_markdown.empty()) {
    o << options.notes_markdown;
    if (options.notes_markdown.back() != '\n') o << "\n";
    o << "\n";
  }
  o << table_one_section(d, methods, ref) << "\n";
  o << table_two_section(d) << "\n";
  o << cost_section(d) << "\n";
  if (options.plots) o << plots_section(d, methods, options, report.images);
  if (options.example_plans) {
    o << examples_section(d, options, report.images, report.warnings);
    o << trees_section(d, options, report.images, report.warnings);
  }
  report.markdown = o.str();
  while (report.markdown.size() > 1 && report.markdown.back() == '\n' &&
         report.markdown[report.markdown.size() - 2] == '\n')
    report.markdown.pop_back();
  return report;
}

void write_report(const Report& report, const std::string& out_path,
                  const std::string& images_dir) {
  std::error_code ec;
  if (!report.images.empty()) {
    fs::create_directories(images_dir, ec);
    if (ec) fail(images_dir, "cannot create: " + ec.message());
    for (const auto& img : report.images)
      write_file_atomic((fs::path(images_dir) / img.file_name).string(), img.svg);
  }
  const fs::path parent = fs::path(out_path).parent_path();
  if (!parent.empty()) {
    fs::create_directories(parent, ec);
    if (ec) fail(parent.string(), "cannot create: " + ec.message());
  }
  write_file_atomic(out_path, report.markdown);
}

std::string relative_link(const std::string& from_file, const std::string& target) {
  const fs::path base = fs::absolute(fs::path(from_file)).parent_path().lexically_normal();
  const fs::path to = fs::absolute(fs::path(target)).lexically_normal();
  fs::path rel = to.lexically_relative(base);
  if (rel.empty()) return to.generic_string();
  std::string s = rel.generic_string();
  while (s.size() > 1 && s.back() == '/') s.pop_back();
  return s;
}

}  // namespace mpcmpnet::bench
