// Benchmark statistics, the summary table and the OMPL benchmark log.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "mpcmpnet/bench/bench.hpp"

namespace mpcmpnet::bench {

Stat describe(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  Stat s;
  s.n = static_cast<int>(v.size());
  if (v.empty()) return s;
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / s.n;
  double ss = 0;
  for (double x : v) ss += (x - s.mean) * (x - s.mean);
  s.std = s.n > 1 ? std::sqrt(ss / (s.n - 1)) : 0.0;
  std::sort(v.begin(), v.end());
  s.median = s.n % 2 ? v[s.n / 2] : 0.5 * (v[s.n / 2 - 1] + v[s.n / 2]);
  return s;
}

namespace {
double mean_of(const std::vector<double>& v) {
  return describe(v).mean;
}

// The time by which a fraction q of `runs` runs were solved, from the successes' sorted times.
double solved_by(const std::vector<double>& sorted_times, int runs, double q) {
  const auto need = static_cast<std::size_t>(std::ceil(q * runs - 1e-9));
  if (need == 0 || sorted_times.size() < need) return kMissing;
  return sorted_times[need - 1];
}
}  // namespace

std::vector<SummaryLine> summarize(const std::vector<BenchRow>& rows) {
  std::vector<std::pair<std::string, std::string>> order;
  std::map<std::pair<std::string, std::string>, std::vector<const BenchRow*>> groups;
  for (const auto& r : rows) {
    const auto k = std::make_pair(r.system, r.planner);
    if (!groups.count(k)) order.push_back(k);
    groups[k].push_back(&r);
  }
  std::vector<SummaryLine> out;
  for (const auto& k : order) {
    const auto& g = groups[k];
    SummaryLine s;
    s.system = k.first;
    s.planner = k.second;
    s.runs = static_cast<int>(g.size());
    std::vector<double> first, ref, cost, ips, tree, mem;
    for (const BenchRow* r : g) {
      if (r->success) {
        ++s.successes;
        first.push_back(r->time_to_first_solution);
        cost.push_back(r->final_cost);
      }
      if (std::isfinite(r->reference_cost)) ++s.with_reference;
      if (std::isfinite(r->time_to_reference)) ref.push_back(r->time_to_reference);
      if (r->wall_time > 0) ips.push_back(static_cast<double>(r->iterations) / r->wall_time);
      tree.push_back(static_cast<double>(r->tree_nodes));
      mem.push_back(r->peak_memory_mb);
    }
    s.success_pct = s.runs ? 100.0 * s.successes / s.runs : 0.0;
    s.first_solution = describe(first);
    std::sort(first.begin(), first.end());
    s.solved_by_50 = solved_by(first, s.runs, 0.5);
    s.solved_by_90 = solved_by(first, s.runs, 0.9);
    s.to_reference = describe(ref);
    s.mean_cost = mean_of(cost);
    s.mean_iterations_per_s = mean_of(ips);
    s.mean_tree_nodes = mean_of(tree);
    s.mean_peak_memory_mb = mean_of(mem);
    out.push_back(s);
  }
  return out;
}

namespace {
std::string num(double x, const char* fmt = "%.3f") {
  if (!std::isfinite(x)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, x);
  return buf;
}
std::string pm(const Stat& s) {
  if (s.n == 0) return "-";
  return num(s.mean) + " ± " + num(s.std);
}
// Pads by display width (the "±" is one column but two bytes).
std::string pad(const std::string& s, std::size_t w, bool right = true) {
  std::size_t cols = 0;
  for (unsigned char c : s)
    if ((c & 0xC0) != 0x80) ++cols;
  if (cols >= w) return s;
  return right ? std::string(w - cols, ' ') + s : s + std::string(w - cols, ' ');
}
}  // namespace

std::string format_summary(const std::vector<SummaryLine>& lines) {
  std::ostringstream o;
  o << pad("system", 10, false) << pad("planner", 16, false) << pad("runs", 6) << pad("success", 9)
    << pad("first solution s: mean ± std", 31) << pad("median", 9) << pad("50% by", 9)
    << pad("90% by", 9) << pad("to reference s: n", 19) << pad("mean ± std", 18) << pad("median", 9)
    << pad("mean cost", 11) << pad("iter/s", 11) << pad("tree", 9) << pad("mem MiB", 9) << "\n";
  for (const auto& s : lines) {
    o << pad(s.system, 10, false) << pad(s.planner, 16, false) << pad(std::to_string(s.runs), 6)
      << pad(num(s.success_pct, "%.1f%%"), 9) << pad(pm(s.first_solution), 31)
      << pad(num(s.first_solution.median), 9) << pad(num(s.solved_by_50), 9)
      << pad(num(s.solved_by_90), 9)
      << pad(s.with_reference
                 ? std::to_string(s.to_reference.n) + "/" + std::to_string(s.with_reference)
                 : std::string("-"),
             19)
      << pad(pm(s.to_reference), 18) << pad(num(s.to_reference.median), 9)
      << pad(num(s.mean_cost), 11) << pad(num(s.mean_iterations_per_s, "%.0f"), 11)
      << pad(num(s.mean_tree_nodes, "%.0f"), 9) << pad(num(s.mean_peak_memory_mb, "%.1f"), 9)
      << "\n";
  }
  return o.str();
}

namespace {

std::string ompl_num(double x) {
  if (!std::isfinite(x)) return "";  // the statistics script reads an empty field as NULL
  std::ostringstream o;
  o.precision(17);
  o << x;
  return o.str();
}

std::string host_name() {
  char buf[256] = {0};
  if (::gethostname(buf, sizeof buf - 1) != 0 || !buf[0]) return "UNKNOWN";
  std::string s = buf;
  for (char& c : s)
    if (c == ' ') c = '_';
  return s;
}

std::string cpu_info() {
  std::ifstream in("/proc/cpuinfo");
  std::string line, model;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) {
      model = line.substr(line.find(':') + 2);
      break;
    }
  std::ostringstream o;
  o << (model.empty() ? "unknown CPU" : model) << ", " << std::thread::hardware_concurrency()
    << " logical cores";
  return o.str();
}

std::string now_string() {
  std::time_t t = std::time(nullptr);
  std::tm tm{};
  ::localtime_r(&t, &tm);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S", &tm);
  return buf;
}

// OMPL's PlannerStatus values and their asString() texts (ompl/base/PlannerStatus.h, 1.5).
constexpr const char* kStatusEnum =
    "status|Unknown status|Invalid start|Invalid goal|Unrecognized goal type|Timeout|"
    "Approximate solution|Exact solution|Crash|Abort";
int ompl_status(const BenchRow& r) {
  if (r.success) return 6;
  if (r.error.empty()) return 4;
  if (r.error.rfind("crashed", 0) == 0 || r.error.rfind("killed", 0) == 0) return 7;
  if (r.error.find("start") != std::string::npos) return 1;
  if (r.error.find("goal") != std::string::npos) return 2;
  return 8;
}

}  // namespace

std::string ompl_log(const std::vector<BenchRow>& rows, const OmplLogInfo& info) {
  std::set<std::string> systems;
  for (const auto& r : rows) systems.insert(r.system);
  const bool many = systems.size() > 1;
  std::vector<std::string> order;
  std::map<std::string, std::vector<const BenchRow*>> planners;
  double total = 0;
  for (const auto& r : rows) {
    const std::string name = many ? r.system + "_" + r.planner : r.planner;
    if (!planners.count(name)) order.push_back(name);
    planners[name].push_back(&r);
    total += r.wall_time;
  }
  std::size_t runs_per_planner = 0;
  for (const auto& [n, v] : planners) runs_per_planner = std::max(runs_per_planner, v.size());

  std::ostringstream o;
  o << "mpcmpnet version 0.1.0\n";
  o << "Experiment " << (info.experiment.empty() ? "NO_NAME" : info.experiment) << "\n";
  std::string sys_list;
  for (const auto& s : systems) sys_list += (sys_list.empty() ? "" : ",") + s;
  o << "1 experiment properties\n";
  o << "systems VARCHAR(128) = " << (sys_list.empty() ? "none" : sys_list) << "\n";
  o << "Running on " << (info.host.empty() ? host_name() : info.host) << "\n";
  o << "Starting at " << (info.date.empty() ? now_string() : info.date) << "\n";
  o << "<<<|\n"
    << info.setup << (info.setup.empty() || info.setup.back() == '\n' ? "" : "\n") << "|>>>\n";
  o << "<<<|\n" << cpu_info() << "\n|>>>\n";
  o << info.seed << " is the random seed\n";
  o << ompl_num(info.time_limit_s) << " seconds per run\n";
  o << "0 MB per run\n";
  o << runs_per_planner << " runs per planner\n";
  o << ompl_num(total) << " seconds spent to collect the data\n";
  o << "1 enum type\n" << kStatusEnum << "\n";
  o << order.size() << " planners\n";
  // Sorted, as OMPL's Benchmark prints them.
  static const std::vector<std::string> props = {"approximate solution BOOLEAN",
                                                 "best cost REAL",
                                                 "graph states INTEGER",
                                                 "iterations INTEGER",
                                                 "memory REAL",
                                                 "problem INTEGER",
                                                 "reference cost REAL",
                                                 "seed INTEGER",
                                                 "solved BOOLEAN",
                                                 "status ENUM",
                                                 "time REAL",
                                                 "time to first solution REAL",
                                                 "time to reference REAL",
                                                 "world INTEGER"};
  for (const auto& name : order) {
    o << name << "\n";
    o << "0 common properties\n";
    o << props.size() << " properties for each run\n";
    for (const auto& p : props) o << p << "\n";
    const auto& v = planners[name];
    o << v.size() << " runs\n";
    for (const BenchRow* r : v) {
      o << 0 << "; "                                            // approximate solution
        << (r->success ? ompl_num(r->final_cost) : "") << "; "  // best cost
        << r->tree_nodes << "; " << r->iterations << "; " << ompl_num(r->peak_memory_mb) << "; "
        << r->problem << "; " << ompl_num(r->reference_cost) << "; " << r->seed << "; "
        << (r->success ? 1 : 0) << "; " << ompl_status(*r) << "; " << ompl_num(r->wall_time) << "; "
        << ompl_num(r->time_to_first_solution) << "; " << ompl_num(r->time_to_reference) << "; "
        << r->world << "; \n";
    }
    // Progress properties: one "best cost,iterations,time," sample per improvement.
    o << "3 progress properties for each run\n"
      << "best cost REAL\n"
      << "iterations INTEGER\n"
      << "time REAL\n";
    o << v.size() << " runs\n";
    for (const BenchRow* r : v) {
      for (const CostSample& c : r->cost_history)
        o << ompl_num(c.cost) << "," << c.iteration << "," << ompl_num(c.time_s) << ",;";
      o << "\n";
    }
    o << ".\n";
  }
  return o.str();
}

}  // namespace mpcmpnet::bench
