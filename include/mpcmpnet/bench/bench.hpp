#pragma once
// The benchmark harness behind `mpcmpnet bench` (docs/BENCHMARKS.md): worlds ×
// problems × planners × seeds, one row per run, appended (and fsync'ed) to DIR/rows.csv and
// DIR/rows.jsonl as each run ends, so an interrupted bench resumes where it stopped; a summary
// table and an OMPL benchmark log (Planner Arena) are regenerated from the rows at the end.
//
// The runner is generic: it calls a RunFn for each run and never names a planner, so this
// library depends neither on OMPL nor on the CLI (the CLI passes a RunFn that calls
// cli::run_planner).
//
// Isolation and memory: with `isolate` (the CLI default) every run executes in a forked child
// process (the parent stays single-threaded, so fork is safe); a crash or a hang is recorded as
// a failed row instead of ending the bench, and peak_memory_mb is exact for the run: the child's
// peak resident set (getrusage ru_maxrss) minus its resident set when the run started (read from
// /proc/self/statm), i.e. how much the run itself grew the process at its peak. Without
// isolation runs execute on `jobs` threads in this process and peak_memory_mb is the growth of
// the process's ru_maxrss across the run: approximate (0 when a run stays below an earlier
// peak; concurrent runs share one number).
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "mpcmpnet/core/io.hpp"
#include "mpcmpnet/planners/planner.hpp"
#include "mpcmpnet/world/world.hpp"

namespace mpcmpnet::bench {

inline constexpr const char* kBenchFormat = "mpcmpnet-bench-v1";
inline constexpr double kMissing = std::numeric_limits<double>::quiet_NaN();

// One run: a planner on one (world, problem) with one seed.
struct BenchTask {
  std::string planner, system;
  int world = 0, problem = 0;
  std::uint64_t seed = 1;
  const World* world_data =
      nullptr;  // owned by the Suite that made the task (may be null in tests)
  std::vector<double> start, goal;
  double reference_cost = kMissing;  // expert cost, when a dataset gives one
  Termination termination;           // time limit, first-solution/anytime, reference threshold
  Json params = Json::object();      // planner parameters (--params planner=JSON)
  // Identifies the run in a results folder: system/planner/world/problem/seed.
  std::string key() const;
};

using RunFn = std::function<PlanResult(const BenchTask&)>;

// One result row. Missing numbers are NaN: empty in CSV, null in JSON.
struct BenchRow {
  std::string planner, system;
  int world = 0, problem = 0;
  std::uint64_t seed = 1;
  bool success = false;
  double time_to_first_solution = kMissing;  // s
  double time_to_reference = kMissing;       // s, first time cost ≤ factor × reference cost
  double final_cost = kMissing;              // s (sum of durations) of the best solution
  double reference_cost = kMissing;
  std::int64_t iterations = 0;
  std::int64_t tree_nodes = 0;
  double peak_memory_mb = kMissing;  // MiB, see the header comment
  double wall_time = 0;              // s, the whole query
  std::string error;                 // "" = the planner returned normally
  // Every improvement of the best solution (time, cost, iteration), first solution first:
  // the run's best cost over time. rows.jsonl only (the CSV keeps one line per run).
  std::vector<CostSample> cost_history;
  // Seconds of the first solution's duration made in each planner stage (PlanResult's; all
  // zero when the planner does not record stages). rows.jsonl: [stage 1, 2, 3]; CSV: the
  // learned share, learned_share(…).
  std::array<double, kSegmentStages> first_solution_stage_time{};
  std::string key() const;
};

BenchRow make_row(const BenchTask& t, const PlanResult& r, double wall_time_s,
                  double peak_memory_mb);

// Row formats (docs/BENCHMARKS.md).
std::string csv_header();                    // no trailing newline
std::string to_csv_line(const BenchRow& r);  // no trailing newline
Json row_to_json(const BenchRow& r);
BenchRow row_from_json(const Json& j, const std::string& where);

// ---- problem sets -------------------------------------------------------------------------
// "0-9", "0,2,5-7", "3" → ids (sorted, unique); errors name `what`.
std::vector<int> parse_id_list(const std::string& text, const std::string& what);
// Seeds: a single number N means 1..N; otherwise a list/ranges as parse_id_list ("7-7" = seed 7).
std::vector<std::uint64_t> parse_seeds(const std::string& text, const std::string& what);

struct SuiteSpec {
  std::vector<std::string> worlds_dirs;  // each holds world_XX.json of one system
  std::vector<int> world_ids;            // e.g. 0..9
  int problems_per_world = 0;  // generated problems 0..N−1 (seed 1); with datasets: cap (0 = all)
  std::vector<std::string> datasets;  // data/<system> folders (one per system) or empty
  std::string role = "test";          // dataset records role
  // Dataset records: "all", or only those a default `mpcmpnet train` holds out for validation
  // ("validation", is_validation_path with the default PairOptions) or trains on ("train").
  // Model selection on training-role problems that no candidate model learned from.
  std::string split = "all";
  std::vector<std::string> planners;
  std::vector<std::uint64_t> seeds;
  double time_limit_s = 10;
  bool anytime = false;
  double reference_factor = 0;         // 0 = the system's (kBenchmark.reference_factor)
  bool stop_at_reference = false;      // anytime runs stop once the reference is reached
  std::map<std::string, Json> params;  // planner → parameters
};

double default_reference_factor(const std::string& system);

struct Suite {
  std::vector<std::unique_ptr<World>> worlds;  // stable addresses for BenchTask::world_data
  std::vector<BenchTask> tasks;                // ordered system, world, problem, seed, planner
  Json config;                                 // what DIR/config.json holds
};

// Loads the worlds, makes (or reads) the problems with their reference costs, and crosses them
// with planners and seeds. Errors name the flag or file at fault.
Suite build_suite(const SuiteSpec& spec);

// The configuration stored in DIR/config.json: {"format", "conditions": {...}, "last_run": {...}}.
// "conditions" are what make two runs of the same key comparable (time limit, mode, reference
// factor, problem source, world/dataset folders per system, parameters per planner); a results
// folder refuses a different value for any of them. Maps (worlds, datasets, params) may gain new
// keys (a new system or planner joins the folder); existing keys must not change.
Json make_config(const SuiteSpec& spec, const std::map<std::string, std::string>& worlds_by_system,
                 const std::map<std::string, std::string>& datasets_by_system);
// Merges `now` into `stored` or throws Error naming the first differing condition.
Json merge_config(const Json& stored, const Json& now, const std::string& where);

// ---- running -------------------------------------------------------------------------------
struct RunOptions {
  std::string out_dir;
  int jobs = 2;          // concurrent runs (each single-threaded)
  bool isolate = false;  // fork a child per run (the CLI's default)
  bool progress = true;  // progress bar with ETA on stderr
  // Isolated runs are killed after time_limit × kill_factor + kill_grace_s (a hung planner).
  double kill_factor = 2.0, kill_grace_s = 60.0;
};

struct BenchOutcome {
  std::vector<BenchRow> rows;  // one per task, in task order (resumed and new)
  int resumed = 0, ran = 0;
  double seconds = 0;  // wall time of this invocation
};

// Runs every task of `tasks` not already in out_dir/rows.jsonl, appending rows as they finish,
// then writes out_dir/ompl.log and out_dir/summary.txt. `config` is checked against (and merged
// into) out_dir/config.json first.
// ompl.log and summary.txt of a results folder, from its configuration and rows.
void write_derived_files(const std::string& out_dir, const Json& config,
                         const std::vector<BenchRow>& rows);

// `bench merge`: results folders of the same configuration (shards of one bench or suite, run
// on other machines) into one new folder, as if one invocation had run them all. Each folder
// with a config.json (a suite has one per part) is merged with its namesakes; rows that ended
// in an error are left out (a resume reruns them); a run in two inputs with different results
// is an error. Returns folders and rows written.
struct MergeSummary {
  std::size_t folders = 0, rows = 0;
};
MergeSummary merge_results(const std::vector<std::string>& inputs, const std::string& out);

BenchOutcome run_bench(const Json& config, const std::vector<BenchTask>& tasks, const RunFn& fn,
                       const RunOptions& options);

// The rows of a rows.jsonl text; `path` names it in errors. A last line without its newline is a
// write that an interruption tore (or one still in progress): it is not parsed, and
// `complete_bytes` is where the complete lines end.
struct ParsedRows {
  std::vector<BenchRow> rows;
  std::size_t complete_bytes = 0;
  bool torn_last_line = false;
};
ParsedRows parse_rows(const std::string& text, const std::string& path);

// Reads out_dir/rows.jsonl for resuming: a torn last line is truncated away from the file.
std::vector<BenchRow> read_rows(const std::string& out_dir);

// ---- statistics ----------------------------------------------------------------------------
struct Stat {
  int n = 0;
  double mean = kMissing, std = kMissing, median = kMissing;  // std: sample (n − 1), 0 for n = 1
};
Stat describe(std::vector<double> values);

struct SummaryLine {
  std::string system, planner;
  int runs = 0, successes = 0;
  double success_pct = 0;
  Stat first_solution;  // over successes
  // Time by which half (nine tenths) of ALL runs had a first solution; missing when fewer
  // solved. Unlike the mean over successes, it compares planners with different success rates
  // fairly: a slower planner's hard runs fail at the limit and drop out of its own mean.
  double solved_by_50 = kMissing, solved_by_90 = kMissing;
  Stat to_reference;                        // over runs that reached the reference
  int with_reference = 0;                   // runs that had a reference cost
  double mean_cost = kMissing;              // over successes
  double mean_iterations_per_s = kMissing;  // over runs with wall time > 0
  double mean_tree_nodes = kMissing;
  double mean_peak_memory_mb = kMissing;
};
// Grouped by (system, planner) in order of first appearance.
std::vector<SummaryLine> summarize(const std::vector<BenchRow>& rows);
std::string format_summary(const std::vector<SummaryLine>& lines);

// ---- OMPL benchmark log (ompl_benchmark_statistics.py / Planner Arena) -----------------------
struct OmplLogInfo {
  std::string experiment = "mpcmpnet_bench";  // one token
  std::string host = "", date = "";           // "" = this machine / now
  std::string setup;                          // free text (the config)
  double time_limit_s = 0;
  std::uint64_t seed = 0;
};
// One experiment; one planner entry per planner (named "<system>_<planner>" when the rows hold
// several systems); run properties per OMPL's Benchmark (time REAL, solved BOOLEAN, status ENUM,
// best cost REAL, iterations INTEGER, graph states INTEGER, memory REAL, ...), and each run's
// best cost over time as OMPL's progress properties (best cost REAL, iterations INTEGER,
// time REAL), one sample per improvement.
std::string ompl_log(const std::vector<BenchRow>& rows, const OmplLogInfo& info);

}  // namespace mpcmpnet::bench
