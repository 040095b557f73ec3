// Benchmark harness: rows, resume, config checks, statistics, OMPL log — on a fake planner.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "mpcmpnet/bench/bench.hpp"
#include "mpcmpnet/bench/suites.hpp"
#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/core/io.hpp"
#include "mpcmpnet/data/pairs.hpp"
#include "mpcmpnet/problems/problems.hpp"
#include "mpcmpnet/world/generate.hpp"
#include "temp_dir.hpp"

namespace mpcmpnet::bench {
namespace {

namespace fs = std::filesystem;

// Bench output folders: the bench creates them.
struct TempDir : mpcmpnet::test_support::TempDir {
  TempDir() : mpcmpnet::test_support::TempDir("mpcmpnet_bench_test", false) {}
};

Json test_config(double time_limit = 1.0) {
  Json c = Json::object();
  c["format"] = kBenchFormat;
  c["conditions"] = {{"time_limit_s", time_limit},
                     {"mode", "first-solution"},
                     {"worlds", {{"fake", "/worlds/fake"}}},
                     {"datasets", Json::object()},
                     {"params", {{"a", Json::object()}, {"b", Json::object()}}}};
  c["last_run"] = Json::object();
  return c;
}

std::vector<BenchTask> fake_tasks() {
  std::vector<BenchTask> tasks;
  for (int w = 0; w < 2; ++w)
    for (int p = 0; p < 3; ++p)
      for (const char* planner : {"a", "b"}) {
        BenchTask t;
        t.planner = planner;
        t.system = "fake";
        t.world = w;
        t.problem = p;
        t.seed = 1;
        t.reference_cost = 10.0;
        t.termination.time_limit_s = 1.0;
        t.termination.record_cost_threshold = 12.0;
        tasks.push_back(t);
      }
  return tasks;
}

// Deterministic: planner "b" fails problem 2; costs and times from the ids.
PlanResult fake_result(const BenchTask& t) {
  PlanResult r;
  r.iterations = 100 * (t.world + 1) + t.problem;
  r.tree_size = 10 + t.problem;
  if (t.planner == "b" && t.problem == 2) {
    r.time_s = 1.0;
    return r;
  }
  r.solved = true;
  r.first_solution_time_s = 0.01 * (t.problem + 1);
  r.cost = t.planner == "a" ? 11.0 : 13.0;
  if (r.cost <= t.termination.record_cost_threshold) r.threshold_time_s = r.first_solution_time_s;
  r.time_s = r.first_solution_time_s;
  return r;
}

RunOptions opts(const std::string& dir, int jobs = 2) {
  RunOptions o;
  o.out_dir = dir;
  o.jobs = jobs;
  o.progress = false;
  return o;
}

int count_lines(const std::string& path) {
  std::ifstream in(path);
  int n = 0;
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) ++n;
  return n;
}

TEST(Bench, WritesOneRowPerRunAndResumesWithoutRerunning) {
  TempDir dir;
  const auto tasks = fake_tasks();
  std::atomic<int> calls{0};
  const RunFn fn = [&](const BenchTask& t) {
    ++calls;
    return fake_result(t);
  };
  // First pass: only the first 5 runs (as if interrupted).
  const std::vector<BenchTask> first(tasks.begin(), tasks.begin() + 5);
  const BenchOutcome o1 = run_bench(test_config(), first, fn, opts(dir.str()));
  EXPECT_EQ(calls.load(), 5);
  EXPECT_EQ(o1.ran, 5);
  EXPECT_EQ(o1.resumed, 0);
  EXPECT_EQ(count_lines(dir.str() + "/rows.jsonl"), 5);
  EXPECT_EQ(count_lines(dir.str() + "/rows.csv"), 6);  // header + rows

  // Second pass: everything; only the missing 7 run.
  const BenchOutcome o2 = run_bench(test_config(), tasks, fn, opts(dir.str()));
  EXPECT_EQ(calls.load(), 12);
  EXPECT_EQ(o2.ran, 7);
  EXPECT_EQ(o2.resumed, 5);
  ASSERT_EQ(o2.rows.size(), tasks.size());
  for (std::size_t i = 0; i < tasks.size(); ++i) EXPECT_EQ(o2.rows[i].key(), tasks[i].key());
  EXPECT_EQ(count_lines(dir.str() + "/rows.jsonl"), 12);
  EXPECT_EQ(count_lines(dir.str() + "/rows.csv"), 13);

  // Third pass: nothing to do, and the derived files (their start date and machine) are kept.
  const std::string log = dir.str() + "/ompl.log";
  write_file_atomic(log, read_text_file(log) + "kept\n");
  const BenchOutcome o3 = run_bench(test_config(), tasks, fn, opts(dir.str()));
  EXPECT_EQ(calls.load(), 12);
  EXPECT_EQ(o3.resumed, 12);
  EXPECT_EQ(read_text_file(log).substr(read_text_file(log).size() - 5), "kept\n");

  // Row contents survive the round trip.
  const auto rows = read_rows(dir.str());
  ASSERT_EQ(rows.size(), 12u);
  for (const auto& r : rows) {
    BenchTask t;
    t.planner = r.planner;
    t.world = r.world;
    t.problem = r.problem;
    t.termination.record_cost_threshold = 12.0;
    const PlanResult want = fake_result(t);
    EXPECT_EQ(r.success, want.solved) << r.key();
    EXPECT_EQ(r.iterations, want.iterations);
    EXPECT_EQ(r.tree_nodes, want.tree_size);
    EXPECT_DOUBLE_EQ(r.reference_cost, 10.0);
    if (want.solved) {
      EXPECT_DOUBLE_EQ(r.final_cost, want.cost);
      EXPECT_DOUBLE_EQ(r.time_to_first_solution, want.first_solution_time_s);
    } else {
      EXPECT_TRUE(std::isnan(r.final_cost));
      EXPECT_TRUE(std::isnan(r.time_to_first_solution));
    }
    EXPECT_EQ(std::isfinite(r.time_to_reference), r.planner == "a");
  }
  // The CSV leaves missing values empty.
  std::ifstream csv(dir.str() + "/rows.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header, csv_header());
}

TEST(Bench, DropsATornLastLineOnResume) {
  TempDir dir;
  const auto tasks = fake_tasks();
  std::atomic<int> calls{0};
  const RunFn fn = [&](const BenchTask& t) {
    ++calls;
    return fake_result(t);
  };
  run_bench(test_config(), std::vector<BenchTask>(tasks.begin(), tasks.begin() + 3), fn,
            opts(dir.str(), 1));
  {
    std::ofstream f(dir.str() + "/rows.jsonl", std::ios::app);
    f << "{\"planner\":\"a\",\"sys";  // an interrupted write
  }
  const BenchOutcome o = run_bench(test_config(), tasks, fn, opts(dir.str(), 1));
  EXPECT_EQ(o.resumed, 3);
  EXPECT_EQ(calls.load(), 12);
  EXPECT_EQ(read_rows(dir.str()).size(), 12u);
}

TEST(Bench, RefusesADifferentConfiguration) {
  TempDir dir;
  const auto tasks = fake_tasks();
  const RunFn fn = [](const BenchTask& t) { return fake_result(t); };
  run_bench(test_config(1.0), std::vector<BenchTask>(tasks.begin(), tasks.begin() + 2), fn,
            opts(dir.str()));
  int calls = 0;
  const RunFn counting = [&](const BenchTask& t) {
    ++calls;
    return fake_result(t);
  };
  try {
    run_bench(test_config(2.0), tasks, counting, opts(dir.str()));
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("time_limit_s"), std::string::npos) << e.what();
  }
  EXPECT_EQ(calls, 0);
  // Different parameters for a planner already in the folder: refused too.
  Json c = test_config(1.0);
  c["conditions"]["params"]["a"] = {{"goal_bias", 0.1}};
  EXPECT_THROW(run_bench(c, tasks, counting, opts(dir.str())), Error);
  // A new planner (new params key) may join.
  Json grown = test_config(1.0);
  grown["conditions"]["params"]["c"] = {{"x", 1}};
  EXPECT_NO_THROW(run_bench(grown, std::vector<BenchTask>(tasks.begin(), tasks.begin() + 2),
                            counting, opts(dir.str())));
  EXPECT_EQ(calls, 0);
}

TEST(Bench, RecordsPlannerErrorsAsFailedRows) {
  TempDir dir;
  auto tasks = fake_tasks();
  tasks.resize(2);
  const RunFn fn = [](const BenchTask& t) -> PlanResult {
    if (t.planner == "b") throw Error("start: in collision");
    return fake_result(t);
  };
  const BenchOutcome o = run_bench(test_config(), tasks, fn, opts(dir.str()));
  ASSERT_EQ(o.rows.size(), 2u);
  EXPECT_TRUE(o.rows[0].success);
  EXPECT_FALSE(o.rows[1].success);
  EXPECT_EQ(o.rows[1].error, "start: in collision");
}

TEST(Bench, IsolatedRunsSurviveACrashingChild) {
  TempDir dir;
  auto tasks = fake_tasks();
  tasks.resize(4);
  const RunFn fn = [](const BenchTask& t) -> PlanResult {
    if (t.planner == "b" && t.problem == 1) std::raise(SIGKILL);
    return fake_result(t);
  };
  RunOptions o = opts(dir.str(), 2);
  o.isolate = true;
  const BenchOutcome out = run_bench(test_config(), tasks, fn, o);
  ASSERT_EQ(out.rows.size(), 4u);
  for (const auto& r : out.rows) {
    if (r.planner == "b" && r.problem == 1) {
      EXPECT_FALSE(r.success);
      EXPECT_EQ(r.error.rfind("crashed: signal", 0), 0u) << r.error;
    } else {
      EXPECT_TRUE(r.success) << r.key() << " " << r.error;
      EXPECT_TRUE(std::isfinite(r.peak_memory_mb));
      EXPECT_GE(r.peak_memory_mb, 0.0);
    }
  }
  EXPECT_EQ(read_rows(dir.str()).size(), 4u);
}

BenchRow hand_row(const std::string& planner, bool ok, double first, double ref_time, double cost,
                  std::int64_t iterations, double wall) {
  BenchRow r;
  r.planner = planner;
  r.system = "acrobot";
  r.success = ok;
  r.time_to_first_solution = ok ? first : kMissing;
  r.time_to_reference = ref_time;
  r.final_cost = ok ? cost : kMissing;
  r.reference_cost = 5.0;
  r.iterations = iterations;
  r.tree_nodes = 7;
  r.peak_memory_mb = 2.0;
  r.wall_time = wall;
  return r;
}

TEST(Bench, SummaryStatisticsOnHandMadeRows) {
  std::vector<BenchRow> rows = {
      hand_row("x", true, 1.0, 1.0, 6.0, 100, 1.0),
      hand_row("x", true, 2.0, kMissing, 8.0, 400, 2.0),
      hand_row("x", true, 6.0, 6.0, 4.0, 600, 6.0),
      hand_row("x", false, 0, kMissing, 0, 1000, 10.0),
      hand_row("y", true, 3.0, kMissing, 9.0, 30, 3.0),
  };
  for (int i = 0; i < 5; ++i) rows[i].problem = i;
  const auto lines = summarize(rows);
  ASSERT_EQ(lines.size(), 2u);
  const SummaryLine& x = lines[0];
  EXPECT_EQ(x.planner, "x");
  EXPECT_EQ(x.runs, 4);
  EXPECT_EQ(x.successes, 3);
  EXPECT_DOUBLE_EQ(x.success_pct, 75.0);
  EXPECT_EQ(x.first_solution.n, 3);
  EXPECT_DOUBLE_EQ(x.first_solution.mean, 3.0);
  EXPECT_DOUBLE_EQ(x.first_solution.std, std::sqrt((4.0 + 1.0 + 9.0) / 2.0));
  EXPECT_DOUBLE_EQ(x.first_solution.median, 2.0);
  EXPECT_EQ(x.to_reference.n, 2);
  EXPECT_EQ(x.with_reference, 4);
  EXPECT_DOUBLE_EQ(x.to_reference.mean, 3.5);
  EXPECT_DOUBLE_EQ(x.to_reference.median, 3.5);
  EXPECT_DOUBLE_EQ(x.mean_cost, 6.0);
  EXPECT_DOUBLE_EQ(x.mean_iterations_per_s, 125.0);  // 100, 200, 100, 100 per s
  // Half of the 4 runs were solved by 2 s; nine tenths (4 runs) never, one run failed.
  EXPECT_DOUBLE_EQ(x.solved_by_50, 2.0);
  EXPECT_FALSE(std::isfinite(x.solved_by_90));
  const SummaryLine& y = lines[1];
  EXPECT_EQ(y.runs, 1);
  EXPECT_DOUBLE_EQ(y.solved_by_50, 3.0);
  EXPECT_DOUBLE_EQ(y.solved_by_90, 3.0);
  EXPECT_DOUBLE_EQ(y.first_solution.std, 0.0);
  EXPECT_EQ(y.to_reference.n, 0);
  const std::string table = format_summary(lines);
  EXPECT_NE(table.find("75.0%"), std::string::npos) << table;
  EXPECT_NE(table.find("3.000 ± 2.646"), std::string::npos) << table;

  const Stat even = describe({4.0, 1.0, 3.0, 2.0, kMissing});
  EXPECT_EQ(even.n, 4);
  EXPECT_DOUBLE_EQ(even.median, 2.5);
}

TEST(Bench, OmplLogHasTheDocumentedStructure) {
  std::vector<BenchRow> rows = {
      hand_row("sst", true, 1.0, 1.0, 6.0, 100, 1.0),
      hand_row("sst", false, 0, kMissing, 0, 1000, 10.0),
      hand_row("ompl-sst", true, 2.0, kMissing, 8.0, 50, 2.0),
  };
  rows[0].cost_history = {{0.5, 8.0, 10}, {1.0, 6.0, 100}};
  OmplLogInfo info;
  info.host = "host";
  info.date = "2024-01-01 00:00:00";
  info.setup = "{}";
  info.time_limit_s = 10;
  info.seed = 1;
  const std::string log = ompl_log(rows, info);
  std::istringstream in(log);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  ASSERT_GT(lines.size(), 20u);
  std::size_t i = 0;
  EXPECT_EQ(lines[i++], "mpcmpnet version 0.1.0");
  EXPECT_EQ(lines[i++], "Experiment mpcmpnet_bench");
  EXPECT_EQ(lines[i++], "1 experiment properties");
  EXPECT_EQ(lines[i++], "systems VARCHAR(128) = acrobot");
  EXPECT_EQ(lines[i++], "Running on host");
  EXPECT_EQ(lines[i++], "Starting at 2024-01-01 00:00:00");
  EXPECT_EQ(lines[i++], "<<<|");
  EXPECT_EQ(lines[i++], "{}");
  EXPECT_EQ(lines[i++], "|>>>");
  EXPECT_EQ(lines[i++], "<<<|");
  ++i;  // cpu info
  EXPECT_EQ(lines[i++], "|>>>");
  EXPECT_EQ(lines[i++], "1 is the random seed");
  EXPECT_EQ(lines[i++], "10 seconds per run");
  EXPECT_EQ(lines[i++], "0 MB per run");
  EXPECT_EQ(lines[i++], "2 runs per planner");
  EXPECT_EQ(lines[i++], "13 seconds spent to collect the data");
  EXPECT_EQ(lines[i++], "1 enum type");
  EXPECT_EQ(lines[i++].rfind("status|Unknown status|", 0), 0u);
  EXPECT_EQ(lines[i++], "2 planners");
  for (const auto& [name, runs] :
       std::vector<std::pair<std::string, int>>{{"sst", 2}, {"ompl-sst", 1}}) {
    EXPECT_EQ(lines[i++], name);
    EXPECT_EQ(lines[i++], "0 common properties");
    const int nprops = std::stoi(lines[i]);
    EXPECT_EQ(lines[i++], std::to_string(nprops) + " properties for each run");
    std::vector<std::string> props(lines.begin() + i, lines.begin() + i + nprops);
    EXPECT_TRUE(std::is_sorted(props.begin(), props.end()));
    for (const char* want : {"time REAL", "solved BOOLEAN", "best cost REAL", "iterations INTEGER",
                             "graph states INTEGER", "memory REAL", "status ENUM"})
      EXPECT_NE(std::find(props.begin(), props.end(), want), props.end()) << want;
    i += nprops;
    EXPECT_EQ(lines[i++], std::to_string(runs) + " runs");
    for (int r = 0; r < runs; ++r) {
      const std::string& l = lines[i++];
      int fields = 0;
      for (std::size_t p = l.find("; "); p != std::string::npos; p = l.find("; ", p + 2)) ++fields;
      EXPECT_EQ(fields, nprops) << l;
      EXPECT_EQ(l.substr(l.size() - 2), "; ");
    }
    // Best cost over time, as OMPL's progress properties (ompl_benchmark_statistics.py: samples
    // "v1,v2,v3," separated by ";", one line per run).
    EXPECT_EQ(lines[i++], "3 progress properties for each run");
    EXPECT_EQ(lines[i++], "best cost REAL");
    EXPECT_EQ(lines[i++], "iterations INTEGER");
    EXPECT_EQ(lines[i++], "time REAL");
    EXPECT_EQ(lines[i++], std::to_string(runs) + " runs");
    for (int r = 0; r < runs; ++r) {
      const std::string& l = lines[i++];
      if (name == "sst" && r == 0) {
        EXPECT_EQ(l, "8,10,0.5,;6,100,1,;");
      }
      if (name == "ompl-sst") {
        EXPECT_EQ(l, "");
      }
    }
    EXPECT_EQ(lines[i++], ".");
  }
  EXPECT_EQ(i, lines.size());
}

// --split keeps the dataset records a default `mpcmpnet train` holds out (validation) or learns
// from (train): disjoint, together all of them, and only with --dataset.
TEST(Bench, SplitSelectsTheTrainersValidationRecords) {
  TempDir dir;
  fs::create_directories(dir.path / "worlds");
  fs::create_directories(dir.path / "data" / "records" / "train" / "w00");
  write_file_atomic((dir.path / "data" / "config.json").string(), Json{{"system", "car"}}.dump());
  const World w = generate_world("car", 0);
  save_world((dir.path / "worlds" / "world_00.json").string(), w);
  const auto problems = generate_problems(w, 60, kDefaultProblemSeed);
  for (const auto& p : problems) {
    const int id = 1000 + p.id;
    const Json record = {{"problem", id},  {"start", p.start}, {"goal", p.goal}, {"cost", 5.0},
                         {"solved", true}, {"role", "train"},  {"world", 0}};
    char name[32];
    std::snprintf(name, sizeof name, "p%05d.json", id);
    write_file_atomic((dir.path / "data" / "records" / "train" / "w00" / name).string(),
                      record.dump());
  }
  const auto ids = [&](const std::string& split) {
    SuiteSpec spec;
    spec.worlds_dirs = {(dir.path / "worlds").string()};
    spec.world_ids = {0};
    spec.datasets = {(dir.path / "data").string()};
    spec.role = "train";
    spec.split = split;
    spec.planners = {"sst"};
    spec.seeds = {1};
    std::set<int> out;
    for (const auto& t : build_suite(spec).tasks) out.insert(t.problem);
    return out;
  };
  const std::set<int> all = ids("all"), val = ids("validation"), train = ids("train");
  EXPECT_EQ(all.size(), 60u);
  EXPECT_FALSE(val.empty());
  EXPECT_FALSE(train.empty());
  for (int id : all) EXPECT_NE(val.count(id), train.count(id)) << id;
  for (int id : val) EXPECT_TRUE(is_validation_path(0, id, PairOptions{})) << id;
  EXPECT_THROW(ids("test"), Error);
  SuiteSpec no_dataset;
  no_dataset.worlds_dirs = {(dir.path / "worlds").string()};
  no_dataset.world_ids = {0};
  no_dataset.problems_per_world = 2;
  no_dataset.split = "validation";
  no_dataset.planners = {"sst"};
  no_dataset.seeds = {1};
  EXPECT_THROW(build_suite(no_dataset), Error);
}

TEST(Bench, ParsesIdListsAndSeeds) {
  EXPECT_EQ(parse_id_list("0-3", "x"), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(parse_id_list("5,1,2-3", "x"), (std::vector<int>{1, 2, 3, 5}));
  EXPECT_THROW(parse_id_list("3-1", "x"), Error);
  EXPECT_THROW(parse_id_list("a", "x"), Error);
  EXPECT_EQ(parse_seeds("3", "s"), (std::vector<std::uint64_t>{1, 2, 3}));
  EXPECT_EQ(parse_seeds("1,2", "s"), (std::vector<std::uint64_t>{1, 2}));
  EXPECT_EQ(parse_seeds("7-7", "s"), (std::vector<std::uint64_t>{7}));
}

TEST(Bench, CsvAndJsonRowsAgree) {
  BenchRow r = hand_row("sst", true, 1.5, kMissing, 6.25, 100, 1.5);
  r.error = "a, \"quoted\" message";
  r.cost_history = {{0.25, 9.0, 3}, {1.5, 6.25, 40}};
  const BenchRow back = row_from_json(row_to_json(r), "test");
  ASSERT_EQ(back.cost_history.size(), 2u);
  EXPECT_DOUBLE_EQ(back.cost_history[1].time_s, 1.5);
  EXPECT_DOUBLE_EQ(back.cost_history[1].cost, 6.25);
  EXPECT_EQ(back.cost_history[1].iteration, 40);
  Json bad = row_to_json(r);
  bad["cost_history"] = Json::array({Json::array({1.0, 2.0})});
  EXPECT_THROW(row_from_json(bad, "test"), Error);
  EXPECT_EQ(back.key(), r.key());
  EXPECT_DOUBLE_EQ(back.final_cost, 6.25);
  EXPECT_TRUE(std::isnan(back.time_to_reference));
  EXPECT_EQ(back.error, r.error);
  const std::string line = to_csv_line(r);
  EXPECT_NE(line.find(",6.25,"), std::string::npos) << line;
  EXPECT_NE(line.find("\"a, \"\"quoted\"\" message\""), std::string::npos) << line;
  EXPECT_NE(line.find(",1.5,,6.25,"), std::string::npos) << line;  // empty time_to_reference
  EXPECT_EQ(line.back(), ',');  // no stages recorded: learned_share empty
  EXPECT_TRUE(row_to_json(r)["first_solution_stage_time"].is_null());
  EXPECT_EQ(csv_header().substr(csv_header().rfind(',') + 1), "learned_share");
}

// Where the first solution came from (PlanResult::first_solution_stage_time) survives the row
// formats; the CSV carries the learned share.
TEST(Bench, RowsCarryTheFirstSolutionsStages) {
  BenchRow r = hand_row("mpnet-tree", true, 0.5, kMissing, 6.0, 100, 0.5);
  r.first_solution_stage_time = {0.0, 3.0, 1.0, 2.0};
  const BenchRow back = row_from_json(row_to_json(r), "test");
  EXPECT_EQ(back.first_solution_stage_time, r.first_solution_stage_time);
  const std::string line = to_csv_line(r);
  EXPECT_EQ(line.substr(line.rfind(',') + 1), "0.666666667") << line;
  Json bad = row_to_json(r);
  bad["first_solution_stage_time"] = Json::array({1.0, -2.0, 0.0});
  EXPECT_THROW(row_from_json(bad, "test"), Error);
  bad["first_solution_stage_time"] = Json::array({1.0, 2.0});
  EXPECT_THROW(row_from_json(bad, "test"), Error);
  EXPECT_NEAR(learned_share({0.0, 1.0, 1.0, 2.0}), 0.5, 1e-12);
  EXPECT_TRUE(std::isnan(learned_share({0.0, 0.0, 0.0, 0.0})));
}

}  // namespace
}  // namespace mpcmpnet::bench

// ---- standard suites (docs/BENCHMARKS.md) ---------------------------------------------------

TEST(BenchSuites, PaperSuiteCoversAllTestProblemsWithTheSpecTimeLimits) {
  const auto parts = mpcmpnet::bench::make_suite("paper", {"acrobot", "car", "quadrotor"}, {});
  ASSERT_EQ(parts.size(), 15u);  // 3 systems × 5 planners
  for (const auto& p : parts) {
    EXPECT_EQ(p.spec.world_ids.size(), 12u) << p.subdir;  // 10 seen + 2 unseen
    EXPECT_EQ(p.spec.problems_per_world, 0) << p.subdir;  // every test record
    EXPECT_EQ(p.spec.role, "test");
    EXPECT_EQ(p.subdir, p.system + "/" + p.planner);
    ASSERT_EQ(p.spec.planners.size(), 1u);
    const bool sst = p.planner == "sst" || p.planner == "ompl-sst";
    EXPECT_EQ(p.spec.anytime, sst) << p.subdir;
    EXPECT_EQ(p.spec.stop_at_reference, sst) << p.subdir;
    EXPECT_EQ(p.jobs, p.planner.starts_with("mpnet") ? 1 : 0)
        << p.subdir;  // batched CEM uses every core
  }
  auto limit = [&](const std::string& system, const std::string& planner) {
    for (const auto& p : parts)
      if (p.system == system && p.planner == planner) return p.spec.time_limit_s;
    return -1.0;
  };
  EXPECT_EQ(limit("acrobot", "mpnet-path"), 50);
  EXPECT_EQ(limit("car", "mpnet-path"), 100);
  EXPECT_EQ(limit("quadrotor", "mpnet-path-nod"), 500);
  EXPECT_EQ(limit("car", "mpnet-tree"), 50);
  EXPECT_EQ(limit("quadrotor", "sst"), 500);
  EXPECT_EQ(limit("acrobot", "ompl-sst"), 100);
}

TEST(BenchSuites, QuickSuiteIsASmallSubsetOfTheSameShape) {
  const auto parts = mpcmpnet::bench::make_suite("quick", {"cartpole"}, {"w", "d"});
  ASSERT_EQ(parts.size(), 5u);
  for (const auto& p : parts) {
    EXPECT_EQ(p.spec.world_ids, (std::vector<int>{0, 1, 2, 3, 10, 11}));
    EXPECT_EQ(p.spec.problems_per_world, 1);
    EXPECT_EQ(p.spec.worlds_dirs, (std::vector<std::string>{"w/cartpole"}));
    EXPECT_EQ(p.spec.datasets, (std::vector<std::string>{"d/cartpole"}));
    EXPECT_LE(p.spec.time_limit_s, 20);
  }
}

// The held-out suite: the 20 held-out worlds, seeds 1–2, every planner (ablations and OMPL's
// SST included) under one stopping rule, and the MPC-MPNet planners on one thread too.
TEST(BenchSuites, HeldoutSuiteRunsEveryPlannerUnderOneRule) {
  const auto parts = mpcmpnet::bench::make_suite("heldout", {"car"}, {"w", "d", "h"});
  ASSERT_EQ(parts.size(), 9u);  // 5 MPC-MPNet planners + sst + ompl-sst + Tree and Path @1
  int one_thread = 0;
  for (const auto& p : parts) {
    EXPECT_EQ(p.spec.world_ids.front(), 100);
    EXPECT_EQ(p.spec.world_ids.size(), 20u);
    EXPECT_EQ(p.spec.seeds, (std::vector<std::uint64_t>{1, 2}));
    EXPECT_EQ(p.spec.worlds_dirs, (std::vector<std::string>{"h/worlds/car"}));
    EXPECT_EQ(p.spec.datasets, (std::vector<std::string>{"h/car"}));
    EXPECT_TRUE(p.spec.anytime && p.spec.stop_at_reference) << p.subdir;
    EXPECT_EQ(p.spec.reference_factor, 1.2);
    EXPECT_EQ(p.spec.time_limit_s, 10);
    if (p.subdir.ends_with("@1")) {
      ++one_thread;
      EXPECT_EQ(p.spec.params.at(p.planner).at("threads"), 1);
      EXPECT_EQ(p.jobs, 2);
    }
  }
  EXPECT_EQ(one_thread, 2);
  // Every planner of a system on the same problems: all of them (car), or the first 5 per world
  // (quadrotor, whose baselines run to the limit; the suite stays within 3 hours).
  for (const auto& p : parts) EXPECT_EQ(p.spec.problems_per_world, 0) << p.subdir;
  for (const auto& p : mpcmpnet::bench::make_suite("heldout", {"quadrotor"}, {"w", "d", "h"}))
    EXPECT_EQ(p.spec.problems_per_world, 5) << p.subdir;
  for (const char* planner : {"mpnet-tree-nolearn", "mpnet-path-nolearn", "ompl-sst"})
    EXPECT_TRUE(std::any_of(parts.begin(), parts.end(), [&](const auto& p) {
      return p.planner == planner;
    })) << planner;
}

TEST(BenchSuites, UnknownSuiteIsAnError) {
  try {
    (void)mpcmpnet::bench::make_suite("huge", {"acrobot"}, {});
    FAIL() << "expected an error";
  } catch (const mpcmpnet::Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown suite 'huge'"), std::string::npos) << e.what();
  }
}
