// Benchmark harness: problem sets, rows, config checks, resumable runner (threads or forked
// children). See include/mpcmpnet/bench/bench.hpp and docs/BENCHMARKS.md.
#include "mpcmpnet/bench/bench.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include "mpcmpnet/core/checked.hpp"
#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/core/progress.hpp"
#include "mpcmpnet/core/timer.hpp"
#include "mpcmpnet/data/expert.hpp"
#include "mpcmpnet/data/pairs.hpp"
#include "mpcmpnet/problems/problems.hpp"
#include "mpcmpnet/systems/registry.hpp"

namespace mpcmpnet::bench {

namespace fs = std::filesystem;

namespace {
std::string make_key(const std::string& system, const std::string& planner, int world, int problem,
                     std::uint64_t seed) {
  return system + "/" + planner + "/w" + std::to_string(world) + "/p" + std::to_string(problem) +
         "/s" + std::to_string(seed);
}
}  // namespace

std::string BenchTask::key() const {
  return make_key(system, planner, world, problem, seed);
}
std::string BenchRow::key() const {
  return make_key(system, planner, world, problem, seed);
}

BenchRow make_row(const BenchTask& t, const PlanResult& r, double wall_time_s,
                  double peak_memory_mb) {
  BenchRow row;
  row.planner = t.planner;
  row.system = t.system;
  row.world = t.world;
  row.problem = t.problem;
  row.seed = t.seed;
  row.success = r.solved;
  if (r.solved && r.first_solution_time_s >= 0)
    row.time_to_first_solution = r.first_solution_time_s;
  if (r.threshold_time_s >= 0) row.time_to_reference = r.threshold_time_s;
  if (r.solved && std::isfinite(r.cost)) row.final_cost = r.cost;
  row.reference_cost = t.reference_cost;
  row.iterations = r.iterations;
  row.tree_nodes = r.tree_size;
  row.peak_memory_mb = peak_memory_mb;
  row.wall_time = wall_time_s;
  if (r.solved) row.cost_history = r.cost_history;
  if (r.solved) row.first_solution_stage_time = r.first_solution_stage_time;
  return row;
}

// ---- row formats -----------------------------------------------------------------------------
namespace {

const char* const kColumns[] = {"planner",
                                "system",
                                "world",
                                "problem",
                                "seed",
                                "success",
                                "time_to_first_solution",
                                "time_to_reference",
                                "final_cost",
                                "reference_cost",
                                "iterations",
                                "tree_nodes",
                                "peak_memory_mb",
                                "wall_time",
                                "error",
                                "learned_share"};

std::string csv_num(double x) {
  if (!std::isfinite(x)) return "";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", x);
  return buf;
}

std::string csv_text(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string o = "\"";
  for (char c : s) {
    if (c == '"') o += '"';
    o += (c == '\n' || c == '\r') ? ' ' : c;
  }
  return o + "\"";
}

Json json_num(double x) {
  return std::isfinite(x) ? Json(x) : Json(nullptr);
}

// [stage 1, stage 2, stage 3] seconds, or null when no stage was recorded.
Json stage_time_to_json(const std::array<double, kSegmentStages>& t) {
  if (!(t[1] > 0 || t[2] > 0 || t[3] > 0)) return Json(nullptr);
  return Json::array({t[1], t[2], t[3]});
}

std::array<double, kSegmentStages> stage_time_from_json(const Json& j, const char* key,
                                                        const std::string& where) {
  std::array<double, kSegmentStages> t{};
  auto it = j.find(key);
  if (it == j.end() || it->is_null()) return t;
  if (!it->is_array() || it->size() != 3)
    fail(where, std::string(key) + " must be [stage 1, stage 2, stage 3] seconds");
  for (int k = 0; k < 3; ++k) t[k + 1] = json_real((*it)[k], where + ": " + key, 0);
  return t;
}

Json cost_history_to_json(const std::vector<CostSample>& h) {
  Json a = Json::array();
  for (const CostSample& c : h) a.push_back(Json::array({c.time_s, c.cost, c.iteration}));
  return a;
}

// [[time, cost, iteration], ...]; absent in rows written before it was recorded.
std::vector<CostSample> cost_history_from_json(const Json& j, const char* key,
                                               const std::string& where) {
  std::vector<CostSample> out;
  auto it = j.find(key);
  if (it == j.end() || it->is_null()) return out;
  if (!it->is_array()) fail(where, std::string(key) + " is not an array");
  for (const Json& e : *it) {
    if (!e.is_array() || e.size() != 3 || !e[0].is_number() || !e[1].is_number() ||
        !e[2].is_number_integer())
      fail(where, std::string(key) + " entries must be [time, cost, iteration]");
    out.push_back({e[0].get<double>(), e[1].get<double>(), e[2].get<std::int64_t>()});
  }
  return out;
}

double num_or_missing(const Json& j, const char* key, const std::string& where) {
  auto it = j.find(key);
  if (it == j.end() || it->is_null()) return kMissing;
  if (!it->is_number()) fail(where, std::string(key) + " is not a number");
  return it->get<double>();
}

}  // namespace

std::string csv_header() {
  std::string s;
  for (const char* c : kColumns) {
    if (!s.empty()) s += ',';
    s += c;
  }
  return s;
}

std::string to_csv_line(const BenchRow& r) {
  std::ostringstream o;
  o << csv_text(r.planner) << ',' << csv_text(r.system) << ',' << r.world << ',' << r.problem << ','
    << r.seed << ',' << (r.success ? 1 : 0) << ',' << csv_num(r.time_to_first_solution) << ','
    << csv_num(r.time_to_reference) << ',' << csv_num(r.final_cost) << ','
    << csv_num(r.reference_cost) << ',' << r.iterations << ',' << r.tree_nodes << ','
    << csv_num(r.peak_memory_mb) << ',' << csv_num(r.wall_time) << ',' << csv_text(r.error) << ','
    << csv_num(learned_share(r.first_solution_stage_time));
  return o.str();
}

Json row_to_json(const BenchRow& r) {
  Json j = Json::object();
  j["planner"] = r.planner;
  j["system"] = r.system;
  j["world"] = r.world;
  j["problem"] = r.problem;
  j["seed"] = r.seed;
  j["success"] = r.success;
  j["time_to_first_solution"] = json_num(r.time_to_first_solution);
  j["time_to_reference"] = json_num(r.time_to_reference);
  j["final_cost"] = json_num(r.final_cost);
  j["reference_cost"] = json_num(r.reference_cost);
  j["iterations"] = r.iterations;
  j["tree_nodes"] = r.tree_nodes;
  j["peak_memory_mb"] = json_num(r.peak_memory_mb);
  j["wall_time"] = r.wall_time;
  j["error"] = r.error;
  j["cost_history"] = cost_history_to_json(r.cost_history);
  j["first_solution_stage_time"] = stage_time_to_json(r.first_solution_stage_time);
  return j;
}

BenchRow row_from_json(const Json& j, const std::string& where) {
  if (!j.is_object()) fail(where, "a row is not a JSON object");
  BenchRow r;
  try {
    r.planner = require_key(j, "planner", where).get<std::string>();
    r.system = require_key(j, "system", where).get<std::string>();
    r.world = require_key(j, "world", where).get<int>();
    r.problem = require_key(j, "problem", where).get<int>();
    r.seed = require_key(j, "seed", where).get<std::uint64_t>();
    r.success = require_key(j, "success", where).get<bool>();
    r.iterations = j.value("iterations", std::int64_t{0});
    r.tree_nodes = j.value("tree_nodes", std::int64_t{0});
    r.error = j.value("error", std::string());
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    fail(where, std::string("malformed row: ") + e.what());
  }
  r.time_to_first_solution = num_or_missing(j, "time_to_first_solution", where);
  r.time_to_reference = num_or_missing(j, "time_to_reference", where);
  r.final_cost = num_or_missing(j, "final_cost", where);
  r.reference_cost = num_or_missing(j, "reference_cost", where);
  r.peak_memory_mb = num_or_missing(j, "peak_memory_mb", where);
  const double wt = num_or_missing(j, "wall_time", where);
  r.wall_time = std::isfinite(wt) ? wt : 0.0;
  r.cost_history = cost_history_from_json(j, "cost_history", where);
  r.first_solution_stage_time = stage_time_from_json(j, "first_solution_stage_time", where);
  return r;
}

// ---- suites ----------------------------------------------------------------------------------
std::vector<int> parse_id_list(const std::string& text, const std::string& what) {
  std::string s = text;
  for (char& c : s)
    if (c == ',' || c == ' ') c = ' ';
  std::istringstream in(s);
  std::set<int> ids;
  std::string tok;
  auto to_int = [&](const std::string& x) {
    std::size_t used = 0;
    long v = -1;
    try {
      v = std::stol(x, &used);
    } catch (...) {
      used = 0;
    }
    if (used != x.size() || x.empty() || v < 0 || v > 1000000)
      fail(what, "'" + text + "' is not a list of non-negative ids or ranges like 0-9");
    return static_cast<int>(v);
  };
  while (in >> tok) {
    const auto dash = tok.find('-');
    if (dash == std::string::npos) {
      ids.insert(to_int(tok));
    } else {
      const int a = to_int(tok.substr(0, dash)), b = to_int(tok.substr(dash + 1));
      if (b < a) fail(what, "range '" + tok + "' is empty");
      for (int i = a; i <= b; ++i) ids.insert(i);
    }
  }
  if (ids.empty()) fail(what, "is empty");
  return {ids.begin(), ids.end()};
}

std::vector<std::uint64_t> parse_seeds(const std::string& text, const std::string& what) {
  const bool single = text.find_first_of(",- ") == std::string::npos;
  const std::vector<int> v = parse_id_list(text, what);
  std::vector<std::uint64_t> seeds;
  if (single) {
    if (v[0] < 1) fail(what, "a single number N means seeds 1..N; N must be at least 1");
    for (int i = 1; i <= v[0]; ++i) seeds.push_back(static_cast<std::uint64_t>(i));
  } else {
    for (int i : v) seeds.push_back(static_cast<std::uint64_t>(i));
  }
  return seeds;
}

double default_reference_factor(const std::string& system) {
  return benchmark_protocol(system).reference_factor;
}

namespace {

// The folder as given, lexically normalised ("./data/x/" → "data/x"): stable across clones
// (unlike an absolute path) and across spellings of the same relative path.
std::string canonical(const std::string& p) {
  std::string s = fs::path(p).lexically_normal().string();
  while (s.size() > 1 && s.back() == '/') s.pop_back();
  return s;
}

struct RefProblem {
  Problem p;
  double reference = kMissing;
};

// Solved records of one role and world of a dataset (its packed shard and per-problem files).
std::vector<RefProblem> dataset_problems(const std::string& dir, const std::string& role, int world,
                                         std::size_t state_dim) {
  std::vector<RefProblem> out;
  for (const Json& j : load_world_records(dir, role, world)) {
    if (!j.value("solved", false)) continue;
    const std::string where = dir + ": record of " + role + " world " + std::to_string(world) +
                              " problem " + j.value("problem", Json()).dump();
    RefProblem rp;
    rp.p.id = require_key(j, "problem", where).get<int>();
    rp.p.start = require_number_array(require_key(j, "start", where), "start", where, state_dim);
    rp.p.goal = require_number_array(require_key(j, "goal", where), "goal", where, state_dim);
    rp.reference = require_finite_number(require_key(j, "cost", where), "cost", where);
    out.push_back(std::move(rp));
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.p.id < b.p.id; });
  return out;
}

std::string dataset_system(const std::string& dir) {
  const fs::path cfg = fs::path(dir) / "config.json";
  std::error_code ec;
  if (!fs::exists(cfg, ec)) fail(dir, "not a dataset folder (no config.json)");
  const Json j = read_json_file(cfg.string());
  return require_key(j, "system", cfg.string()).get<std::string>();
}

}  // namespace

Json make_config(const SuiteSpec& spec, const std::map<std::string, std::string>& worlds_by_system,
                 const std::map<std::string, std::string>& datasets_by_system) {
  Json cond = Json::object();
  cond["time_limit_s"] = spec.time_limit_s;
  cond["mode"] = spec.anytime ? "anytime" : "first-solution";
  cond["reference_factor"] = spec.reference_factor > 0 ? Json(spec.reference_factor) : Json("spec");
  cond["stop_at_reference"] = spec.stop_at_reference;
  cond["problems"] = spec.datasets.empty()
                         ? Json("generated, problem seed " + std::to_string(kDefaultProblemSeed))
                         : Json("dataset role " + spec.role);
  if (spec.split != "all") cond["split"] = spec.split;  // absent for "all": old folders resume
  cond["worlds"] = worlds_by_system;
  cond["datasets"] = datasets_by_system;
  Json params = Json::object();
  for (const auto& p : spec.planners)
    params[p] = spec.params.count(p) ? spec.params.at(p) : Json::object();
  cond["params"] = params;
  Json last = Json::object();
  last["planners"] = spec.planners;
  last["seeds"] = spec.seeds;
  last["world_ids"] = spec.world_ids;
  last["problems_per_world"] = spec.problems_per_world;
  Json c = Json::object();
  c["format"] = kBenchFormat;
  c["conditions"] = cond;
  c["last_run"] = last;
  return c;
}

Json merge_config(const Json& stored, const Json& now, const std::string& where) {
  if (!stored.is_object() || stored.value("format", std::string()) != kBenchFormat)
    fail(where, std::string("not a ") + kBenchFormat + " configuration");
  const Json& a = require_key(stored, "conditions", where);
  const Json& b = require_key(now, "conditions", where);
  Json merged = now;
  static const std::set<std::string> maps = {"worlds", "datasets", "params"};
  for (auto it = b.begin(); it != b.end(); ++it) {
    const std::string& k = it.key();
    if (!a.contains(k)) fail(where, "the stored configuration has no '" + k + "'");
    if (maps.count(k)) {
      Json m = a.at(k);
      for (auto e = it->begin(); e != it->end(); ++e) {
        if (m.contains(e.key()) && m.at(e.key()) != e.value())
          fail(where, "this results folder was made with " + k + "[" + e.key() +
                          "] = " + m.at(e.key()).dump() + ", not " + e.value().dump() +
                          " — use another --out folder to compare a different configuration");
        m[e.key()] = e.value();
      }
      merged["conditions"][k] = m;
    } else if (a.at(k) != *it) {
      fail(where, "this results folder was made with " + k + " = " + a.at(k).dump() + ", not " +
                      it->dump() +
                      " — use another --out folder to compare a different configuration");
    }
  }
  return merged;
}

Suite build_suite(const SuiteSpec& spec) {
  if (spec.worlds_dirs.empty()) fail("--worlds", "give at least one worlds folder");
  if (spec.world_ids.empty()) fail("--world-ids", "no worlds selected");
  if (spec.split != "all" && spec.split != "train" && spec.split != "validation")
    fail("--split", "must be all, train or validation (got '" + spec.split + "')");
  if (spec.split != "all" && spec.datasets.empty()) fail("--split", "needs --dataset");
  if (spec.planners.empty()) fail("--planners", "no planners");
  if (spec.seeds.empty()) fail("--seeds", "no seeds");
  if (!(spec.time_limit_s > 0)) fail("--time-limit", "must be positive");
  if (spec.datasets.empty() && spec.problems_per_world <= 0)
    fail("--problems-per-world", "give a positive count (or --dataset)");
  if (spec.reference_factor < 0) fail("--reference-factor", "must be positive");
  for (const auto& [p, j] : spec.params)
    if (std::find(spec.planners.begin(), spec.planners.end(), p) == spec.planners.end())
      fail("--params", "'" + p + "' is not among --planners");

  std::map<std::string, std::string> datasets_by_system;
  for (const auto& d : spec.datasets) {
    const std::string s = dataset_system(d);
    if (datasets_by_system.count(s)) fail("--dataset", "two datasets for " + s);
    datasets_by_system[s] = canonical(d);
  }

  Suite suite;
  std::map<std::string, std::string> worlds_by_system;
  struct Item {
    const World* w;
    Problem p;
    double ref;
  };
  std::vector<Item> items;
  for (const auto& dir : spec.worlds_dirs) {
    std::string system;
    for (int id : spec.world_ids) {
      const std::string path = world_base(dir, id) + ".json";
      std::error_code ec;
      if (!fs::exists(path, ec)) fail("--worlds", path + " does not exist");
      auto w = std::make_unique<World>(load_world(path));
      if (system.empty()) system = w->system;
      if (w->system != system)
        fail(path, "is a " + w->system + " world; " + dir + " also holds " + system + " worlds");
      const World* wp = w.get();
      suite.worlds.push_back(std::move(w));
      const int wid = wp->id >= 0 ? wp->id : id;
      if (!spec.datasets.empty()) {
        auto it = datasets_by_system.find(system);
        if (it == datasets_by_system.end()) fail("--dataset", "no dataset given for " + system);
        // State dimension from the generator: the first generated problem has the right size.
        const std::size_t dim = generate_problems(*wp, 1, kDefaultProblemSeed).at(0).start.size();
        auto probs = dataset_problems(it->second, spec.role, wid, dim);
        if (spec.split != "all") {
          const PairOptions split_options;  // the trainer's default split (seed, val_fraction)
          const bool want_validation = spec.split == "validation";
          std::erase_if(probs, [&](const RefProblem& rp) {
            return is_validation_path(wid, rp.p.id, split_options) != want_validation;
          });
        }
        if (spec.problems_per_world > 0 && static_cast<int>(probs.size()) > spec.problems_per_world)
          probs.resize(spec.problems_per_world);
        for (auto& rp : probs) items.push_back({wp, std::move(rp.p), rp.reference});
      } else {
        for (auto& p : generate_problems(*wp, spec.problems_per_world, kDefaultProblemSeed))
          items.push_back({wp, std::move(p), kMissing});
      }
    }
    if (worlds_by_system.count(system)) fail("--worlds", "two worlds folders for " + system);
    worlds_by_system[system] = canonical(dir);
  }
  for (const auto& [s, d] : datasets_by_system)
    if (!worlds_by_system.count(s))
      fail("--dataset", d + " is for " + s + ", but no --worlds folder is");
  if (items.empty())
    fail("bench", "no problems (is the dataset's role '" + spec.role + "' empty?)");

  for (const auto& it : items) {
    const double factor =
        spec.reference_factor > 0 ? spec.reference_factor : default_reference_factor(it.w->system);
    for (std::uint64_t seed : spec.seeds)
      for (const auto& planner : spec.planners) {
        BenchTask t;
        t.planner = planner;
        t.system = it.w->system;
        t.world = it.w->id >= 0 ? it.w->id : 0;
        t.problem = it.p.id;
        t.seed = seed;
        t.world_data = it.w;
        t.start = it.p.start;
        t.goal = it.p.goal;
        t.reference_cost = it.ref;
        t.termination.time_limit_s = spec.time_limit_s;
        t.termination.stop_at_first_solution = !spec.anytime;
        if (std::isfinite(it.ref)) {
          t.termination.record_cost_threshold = factor * it.ref;
          if (spec.anytime && spec.stop_at_reference) t.termination.cost_bound = factor * it.ref;
        }
        if (spec.params.count(planner)) t.params = spec.params.at(planner);
        suite.tasks.push_back(std::move(t));
      }
  }
  suite.config = make_config(spec, worlds_by_system, datasets_by_system);
  return suite;
}

// ---- results folder --------------------------------------------------------------------------
namespace {

std::string rows_jsonl(const std::string& dir) {
  return (fs::path(dir) / "rows.jsonl").string();
}
std::string rows_csv(const std::string& dir) {
  return (fs::path(dir) / "rows.csv").string();
}

void write_all(int fd, const std::string& s, const std::string& path) {
  std::size_t off = 0;
  while (off < s.size()) {
    const ssize_t n = ::write(fd, s.data() + off, s.size() - off);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail(path, std::string("write failed: ") + std::strerror(errno));
    }
    off += static_cast<std::size_t>(n);
  }
}

// Appends rows to both files; each write is fsync'ed before the call returns.
class RowWriter {
 public:
  explicit RowWriter(const std::string& dir) : jsonl_(rows_jsonl(dir)), csv_(rows_csv(dir)) {
    fj_ = ::open(jsonl_.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
    if (fj_ < 0) fail(jsonl_, std::string("cannot open: ") + std::strerror(errno));
    fc_ = ::open(csv_.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
    if (fc_ < 0) fail(csv_, std::string("cannot open: ") + std::strerror(errno));
  }
  ~RowWriter() {
    ::close(fj_);
    ::close(fc_);
  }
  RowWriter(const RowWriter&) = delete;
  RowWriter& operator=(const RowWriter&) = delete;
  void append(const BenchRow& r) {
    // JSONL first: it is the record resume reads; the CSV is rebuilt from it on resume.
    write_all(fj_, row_to_json(r).dump() + "\n", jsonl_);
    ::fsync(fj_);
    write_all(fc_, to_csv_line(r) + "\n", csv_);
    ::fsync(fc_);
  }

 private:
  std::string jsonl_, csv_;
  int fj_ = -1, fc_ = -1;
};

long current_rss_kb() {
  std::ifstream in("/proc/self/statm");
  long size = 0, resident = 0;
  if (!(in >> size >> resident)) return 0;
  return resident * (::sysconf(_SC_PAGESIZE) / 1024);
}

long max_rss_kb() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

Json result_to_json(const PlanResult& r) {
  return Json{{"solved", r.solved},
              {"cost", std::isfinite(r.cost) ? Json(r.cost) : Json(nullptr)},
              {"time_s", r.time_s},
              {"first_solution_time_s", r.first_solution_time_s},
              {"threshold_time_s", r.threshold_time_s},
              {"iterations", r.iterations},
              {"tree_size", r.tree_size},
              {"cost_history", cost_history_to_json(r.cost_history)},
              {"first_solution_stage_time", stage_time_to_json(r.first_solution_stage_time)}};
}

PlanResult result_from_json(const Json& j) {
  PlanResult r;
  r.solved = j.at("solved").get<bool>();
  r.cost =
      j.at("cost").is_null() ? std::numeric_limits<double>::infinity() : j.at("cost").get<double>();
  r.time_s = j.at("time_s").get<double>();
  r.first_solution_time_s = j.at("first_solution_time_s").get<double>();
  r.threshold_time_s = j.at("threshold_time_s").get<double>();
  r.iterations = j.at("iterations").get<std::int64_t>();
  r.tree_size = j.at("tree_size").get<std::int64_t>();
  r.cost_history = cost_history_from_json(j, "cost_history", "a run's result");
  r.first_solution_stage_time =
      stage_time_from_json(j, "first_solution_stage_time", "a run's result");
  return r;
}

BenchRow error_row(const BenchTask& t, const std::string& error, double wall) {
  BenchRow row = make_row(t, PlanResult{}, wall, kMissing);
  row.error = error;
  return row;
}

using RowSink = std::function<void(std::size_t, BenchRow)>;

void run_threads(const std::vector<const BenchTask*>& todo, const RunFn& fn, int jobs,
                 const RowSink& sink) {
  std::atomic<std::size_t> next{0};
  std::mutex m;
  std::exception_ptr sink_error;
  auto work = [&] {
    for (std::size_t i = next++; i < todo.size(); i = next++) {
      const BenchTask& t = *todo[i];
      const long rss0 = max_rss_kb();
      const Stopwatch clock;
      BenchRow row;
      try {
        const PlanResult r = fn(t);
        row = make_row(t, r, clock.seconds(), (max_rss_kb() - rss0) / 1024.0);
      } catch (const std::exception& e) {
        row = error_row(t, e.what(), clock.seconds());
      }
      std::lock_guard<std::mutex> lk(m);
      if (sink_error) return;
      try {
        sink(i, std::move(row));
      } catch (...) {
        sink_error = std::current_exception();
        next = todo.size();
      }
    }
  };
  const int n = std::max(1, std::min<int>(jobs, static_cast<int>(todo.size())));
  if (n == 1) {
    work();
  } else {
    std::vector<std::thread> pool;
    for (int k = 0; k < n; ++k) pool.emplace_back(work);
    for (auto& th : pool) th.join();
  }
  if (sink_error) std::rethrow_exception(sink_error);
}

// Child side of an isolated run: run, write the result as one JSON text to fd, _exit.
[[noreturn]] void child_run(const BenchTask& t, const RunFn& fn, int fd) {
  Json out = Json::object();
  const long rss0 = current_rss_kb();
  const Stopwatch clock;
  try {
    out["result"] = result_to_json(fn(t));
  } catch (const std::exception& e) {
    out["error"] = std::string(e.what());
  } catch (...) {
    out["error"] = "unknown exception";
  }
  out["wall"] = clock.seconds();
  out["peak_kb"] = max_rss_kb() - rss0;
  const std::string s = out.dump();
  std::size_t off = 0;
  while (off < s.size()) {
    const ssize_t n = ::write(fd, s.data() + off, s.size() - off);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) ::_exit(3);
    off += static_cast<std::size_t>(n);
  }
  ::close(fd);
  ::_exit(0);
}

void run_forked(const std::vector<const BenchTask*>& todo, const RunFn& fn, int jobs,
                const RunOptions& opt, const RowSink& sink) {
  struct Child {
    pid_t pid;
    int fd;
    std::size_t index;
    std::string data;
    Stopwatch clock;
    bool killed = false;
  };
  std::vector<Child> active;
  std::size_t next = 0;
  const int n = std::max(1, jobs);
  auto reap = [&](Child& c) {
    int status = 0;
    while (::waitpid(c.pid, &status, 0) < 0 && errno == EINTR) {
    }
    const BenchTask& t = *todo[c.index];
    const double wall = c.clock.seconds();
    BenchRow row;
    if (c.killed) {
      row = error_row(t, "killed: still running after " + std::to_string(wall) + " s", wall);
    } else if (WIFSIGNALED(status)) {
      row = error_row(t,
                      "crashed: signal " + std::to_string(WTERMSIG(status)) + " (" +
                          strsignal(WTERMSIG(status)) + ")",
                      wall);
    } else if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      row = error_row(t, "crashed: exit status " + std::to_string(WEXITSTATUS(status)), wall);
    } else {
      try {
        const Json j = Json::parse(c.data);
        const double w = j.at("wall").get<double>();
        if (j.contains("error")) {
          row = error_row(t, j.at("error").get<std::string>(), w);
        } else {
          row = make_row(t, result_from_json(j.at("result")), w,
                         j.at("peak_kb").get<double>() / 1024.0);
        }
      } catch (const std::exception& e) {
        row = error_row(t, std::string("crashed: unreadable result (") + e.what() + ")", wall);
      }
    }
    sink(c.index, std::move(row));
  };
  try {
    while (next < todo.size() || !active.empty()) {
      while (next < todo.size() && static_cast<int>(active.size()) < n) {
        int fds[2];
        if (::pipe2(fds, O_CLOEXEC) != 0)
          fail("bench", std::string("pipe: ") + std::strerror(errno));
        std::fflush(stdout);
        std::fflush(stderr);
        const pid_t pid = ::fork();
        if (pid < 0) fail("bench", std::string("fork: ") + std::strerror(errno));
        if (pid == 0) {
          ::close(fds[0]);
          for (const Child& c : active) ::close(c.fd);
          child_run(*todo[next], fn, fds[1]);
        }
        ::close(fds[1]);
        active.push_back(Child{pid, fds[0], next, {}, Stopwatch{}, false});
        ++next;
      }
      std::vector<pollfd> pfds;
      for (const Child& c : active) pfds.push_back({c.fd, POLLIN, 0});
      const int pr = ::poll(pfds.data(), pfds.size(), 200);
      if (pr < 0 && errno != EINTR) fail("bench", std::string("poll: ") + std::strerror(errno));
      std::vector<std::size_t> done;
      for (std::size_t k = 0; k < active.size(); ++k) {
        Child& c = active[k];
        if (pr > 0 && (pfds[k].revents & (POLLIN | POLLHUP | POLLERR))) {
          char buf[4096];
          const ssize_t got = ::read(c.fd, buf, sizeof buf);
          if (got > 0) {
            c.data.append(buf, static_cast<std::size_t>(got));
          } else if (got == 0 || errno != EINTR) {
            ::close(c.fd);
            done.push_back(k);
            continue;
          }
        }
        const double limit =
            todo[c.index]->termination.time_limit_s * opt.kill_factor + opt.kill_grace_s;
        if (!c.killed && c.clock.seconds() > limit) {
          ::kill(c.pid, SIGKILL);
          c.killed = true;
        }
      }
      for (auto it = done.rbegin(); it != done.rend(); ++it) {
        Child c = std::move(active[*it]);
        active.erase(active.begin() + static_cast<std::ptrdiff_t>(*it));
        reap(c);
      }
    }
  } catch (...) {
    for (Child& c : active) {
      ::kill(c.pid, SIGKILL);
      ::close(c.fd);
      ::waitpid(c.pid, nullptr, 0);
    }
    throw;
  }
}

}  // namespace

ParsedRows parse_rows(const std::string& text, const std::string& path) {
  ParsedRows out;
  std::size_t pos = 0;
  int line_no = 0;
  while (pos < text.size()) {
    const std::size_t nl = text.find('\n', pos);
    ++line_no;
    if (nl == std::string::npos) {
      out.torn_last_line = true;
      break;
    }
    const std::string line = text.substr(pos, nl - pos);
    pos = nl + 1;
    if (line.find_first_not_of(" \t\r") != std::string::npos) {
      const std::string where = path + ":" + std::to_string(line_no);
      Json j;
      try {
        j = Json::parse(line);
      } catch (const std::exception& e) {
        fail(where, std::string("malformed JSON: ") + e.what());
      }
      out.rows.push_back(row_from_json(j, where));
    }
    out.complete_bytes = pos;
  }
  return out;
}

std::vector<BenchRow> read_rows(const std::string& out_dir) {
  const std::string path = rows_jsonl(out_dir);
  std::error_code ec;
  if (!fs::exists(path, ec)) return {};
  ParsedRows parsed = parse_rows(read_text_file(path), path);
  if (parsed.torn_last_line) {
    ::truncate(path.c_str(), static_cast<off_t>(parsed.complete_bytes));
    std::fprintf(stderr, "mpcmpnet bench: dropped an incomplete last line of %s\n", path.c_str());
  }
  return std::move(parsed.rows);
}

BenchOutcome run_bench(const Json& config, const std::vector<BenchTask>& tasks, const RunFn& fn,
                       const RunOptions& opt) {
  if (opt.out_dir.empty()) fail("--out", "a results folder is required");
  if (opt.jobs < 1) fail("--jobs", "must be at least 1");
  const Stopwatch clock;
  fs::create_directories(opt.out_dir);
  const std::string cfg_path = (fs::path(opt.out_dir) / "config.json").string();
  std::error_code ec;
  Json cfg = config;
  if (fs::exists(cfg_path, ec)) {
    cfg = merge_config(read_json_file(cfg_path), config, cfg_path);
  } else if (fs::exists(rows_jsonl(opt.out_dir), ec)) {
    fail(
        opt.out_dir,
        "holds rows.jsonl but no config.json; refusing to add to results of unknown configuration");
  }
  write_file_atomic(cfg_path, cfg.dump(1) + "\n");

  // Resume: what is already done, and a CSV that matches the JSONL exactly. A row that ended in
  // an error (a model that would not load, a crash) is not a result: it is dropped and run again.
  std::map<std::string, BenchRow> done;
  {
    const std::vector<BenchRow> previous = read_rows(opt.out_dir);
    std::string csv = csv_header() + "\n", jsonl;
    std::size_t dropped = 0;
    for (const auto& r : previous) {
      if (!r.error.empty()) {
        ++dropped;
        continue;
      }
      csv += to_csv_line(r) + "\n";
      jsonl += row_to_json(r).dump() + "\n";
      done.emplace(r.key(), r);
    }
    if (dropped > 0) {
      write_file_atomic(rows_jsonl(opt.out_dir), jsonl);
      std::fprintf(stderr, "mpcmpnet bench: %zu runs of %s ended in an error; running them again\n",
                   dropped, opt.out_dir.c_str());
    }
    write_file_atomic(rows_csv(opt.out_dir), csv);
  }

  BenchOutcome out;
  std::vector<std::optional<BenchRow>> slots(tasks.size());
  std::vector<const BenchTask*> todo;
  std::vector<std::size_t> todo_slot;
  std::set<std::string> seen;
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    const std::string k = tasks[i].key();
    if (!seen.insert(k).second) fail("bench", "the run " + k + " is listed twice");
    auto it = done.find(k);
    if (it != done.end()) {
      slots[i] = it->second;
      ++out.resumed;
    } else {
      todo.push_back(&tasks[i]);
      todo_slot.push_back(i);
    }
  }
  if (out.resumed > 0 && opt.progress)
    std::fprintf(stderr, "mpcmpnet bench: %d of %zu runs already in %s; running the other %zu\n",
                 out.resumed, tasks.size(), opt.out_dir.c_str(), todo.size());

  if (!todo.empty()) {
    RowWriter writer(opt.out_dir);
    Progress progress("bench", todo.size(), opt.progress);
    RowSink sink = [&](std::size_t i, BenchRow row) {
      writer.append(row);
      char note[160];
      std::snprintf(
          note, sizeof note, "%s %s w%02d p%d s%llu: %s %.2f s", row.system.c_str(),
          row.planner.c_str(), row.world, row.problem, static_cast<unsigned long long>(row.seed),
          row.success ? "solved" : (row.error.empty() ? "unsolved" : "error"), row.wall_time);
      slots[todo_slot[i]] = std::move(row);
      ++out.ran;
      progress.advance(1, note);
    };
    if (opt.isolate)
      run_forked(todo, fn, opt.jobs, opt, sink);
    else
      run_threads(todo, fn, opt.jobs, sink);
    progress.finish();
  }

  for (auto& s : slots) out.rows.push_back(std::move(*s));

  // A folder resumed with nothing left to run keeps its log (its start date and machine).
  const fs::path dir(opt.out_dir);
  if (out.ran > 0 || !fs::exists(dir / "ompl.log") || !fs::exists(dir / "summary.txt"))
    write_derived_files(opt.out_dir, cfg, out.rows);
  out.seconds = clock.seconds();
  return out;
}

void write_derived_files(const std::string& out_dir, const Json& config,
                         const std::vector<BenchRow>& rows) {
  OmplLogInfo info;
  info.setup = config.dump(1);
  info.time_limit_s = config.at("conditions").value("time_limit_s", 0.0);
  info.seed = rows.empty() ? 0 : rows.front().seed;
  write_file_atomic((fs::path(out_dir) / "ompl.log").string(), ompl_log(rows, info));
  write_file_atomic((fs::path(out_dir) / "summary.txt").string(), format_summary(summarize(rows)));
}

namespace {

// One results folder (config.json + rows.jsonl) from several with the same configuration.
std::size_t merge_folder(const std::vector<fs::path>& inputs, const fs::path& out) {
  Json cfg;
  std::vector<BenchRow> rows;
  std::map<std::string, std::pair<Json, std::string>> seen;  // key → row, input it came from
  for (const fs::path& in : inputs) {
    const std::string cfg_path = (in / "config.json").string();
    const Json c = read_json_file(cfg_path);
    cfg = cfg.is_null() ? c : merge_config(cfg, c, cfg_path);
    for (const BenchRow& r : read_rows(in.string())) {
      if (!r.error.empty()) continue;  // not a result; a resume of the merged folder reruns it
      const Json j = row_to_json(r);
      auto [it, fresh] = seen.emplace(r.key(), std::make_pair(j, in.string()));
      if (fresh) {
        rows.push_back(r);
      } else if (it->second.first != j) {
        fail(in.string(), "the run " + r.key() + " is also in " + it->second.second +
                              " with another result; shards must not overlap");
      }
    }
  }
  std::error_code ec;
  if (fs::exists(out / "rows.jsonl", ec))
    fail(out.string(), "already holds results; merge into a new folder");
  fs::create_directories(out);
  std::string jsonl, csv = csv_header() + "\n";
  for (const BenchRow& r : rows) {
    jsonl += row_to_json(r).dump() + "\n";
    csv += to_csv_line(r) + "\n";
  }
  write_file_atomic((out / "config.json").string(), cfg.dump(1) + "\n");
  write_file_atomic(rows_jsonl(out.string()), jsonl);
  write_file_atomic(rows_csv(out.string()), csv);
  write_derived_files(out.string(), cfg, rows);
  for (const fs::path& in : inputs)  // saved plans: one file per run, disjoint across shards
    if (fs::is_directory(in / "plans", ec))
      for (const auto& f : fs::directory_iterator(in / "plans")) {
        fs::create_directories(out / "plans");
        fs::copy_file(f.path(), out / "plans" / f.path().filename(),
                      fs::copy_options::skip_existing);
      }
  return rows.size();
}

}  // namespace

MergeSummary merge_results(const std::vector<std::string>& inputs, const std::string& out) {
  if (inputs.empty()) fail("--inputs", "no results folders given");
  MergeSummary summary;
  std::vector<fs::path> ins;
  std::error_code ec;
  for (const auto& i : inputs) {
    if (!fs::is_directory(i, ec)) fail(i, "no such results folder");
    ins.emplace_back(i);
  }
  // Every folder with a config.json, relative to its input (a suite has one per part).
  std::set<fs::path> folders;
  for (const fs::path& in : ins) {
    if (fs::exists(in / "config.json", ec)) folders.insert(".");
    for (const auto& e : fs::recursive_directory_iterator(in))
      if (e.is_regular_file() && e.path().filename() == "config.json" &&
          e.path().parent_path() != in)
        folders.insert(fs::relative(e.path().parent_path(), in));
  }
  if (folders.empty()) fail(inputs.front(), "holds no results (no config.json)");
  for (const fs::path& rel : folders) {
    std::vector<fs::path> parts;
    for (const fs::path& in : ins)
      if (fs::exists(in / rel / "config.json", ec)) parts.push_back(in / rel);
    summary.rows += merge_folder(parts, fs::path(out) / rel);
    ++summary.folders;
  }
  // A suite's description: the first input's, with every input's commands.
  Json suite;
  for (const fs::path& in : ins) {
    if (!fs::exists(in / "suite.json", ec)) continue;
    const Json s = read_json_file((in / "suite.json").string());
    if (suite.is_null()) {
      suite = s;
    } else if (s.contains("command") && s["command"].is_string()) {
      suite["command"] =
          suite.value("command", std::string()) + "\n" + s["command"].get<std::string>();
    }
  }
  if (!suite.is_null())
    write_file_atomic((fs::path(out) / "suite.json").string(), suite.dump(1) + "\n");
  return summary;
}

}  // namespace mpcmpnet::bench
