// mpcmpnet bench: worlds × problems × planners × seeds → rows.csv / rows.jsonl, a summary table
// and an OMPL benchmark log (docs/BENCHMARKS.md).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "commands.hpp"
#include "mpcmpnet/bench/bench.hpp"
#include "mpcmpnet/bench/suites.hpp"
#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/core/io.hpp"
#include "mpcmpnet/plan/plan.hpp"
#include "mpcmpnet/planning/planning.hpp"
#include "mpcmpnet/systems/registry.hpp"

namespace mpcmpnet::cli {

namespace {

namespace fs = std::filesystem;

struct BenchCli {
  std::vector<std::string> worlds, datasets, params;
  std::string world_ids = "0-9", planners = "sst", seeds = "1", role = "test", split = "all", out,
              suite, systems, shard;
  int problems_per_world = 0, jobs = 2, save_plans = 0, shard_index = 0, shard_count = 1;
  double time_limit = 10.0, reference_factor = 0.0;
  bool anytime = false, stop_at_reference = false, in_process = false, quiet = false;
};

std::vector<std::string> split_names(const std::string& text) {
  std::string s = text;
  for (char& ch : s)
    if (ch == ',') ch = ' ';
  std::istringstream in(s);
  std::vector<std::string> out;
  std::string name;
  while (in >> name)
    if (std::find(out.begin(), out.end(), name) == out.end()) out.push_back(name);
  return out;
}

void check_planner_name(const std::string& name) {
  if (is_known_planner(name)) return;
  std::string known;
  for (const auto& n : planner_names()) known += (known.empty() ? "" : ", ") + n;
  fail("--planners", "unknown planner '" + name + "' (known: " + known + ")");
}

// Planners that load a model (the -nolearn ablations use none).
bool is_learned(const std::string& planner) {
  return planner.starts_with("mpnet") && !planner.ends_with("-nolearn");
}

// Runs one bench folder. Plans of solved runs on problems with id < save_plans are written to
// OUT/plans/ (for pictures and for checking them with `mpcmpnet verify`).
bench::BenchOutcome run_spec(const bench::SuiteSpec& spec, const std::string& out,
                             const BenchCli& o, int jobs) {
  bench::Suite suite = bench::build_suite(spec);
  // A shard runs every K-th task of the full list: the shards of one bench are disjoint, cover
  // it, and keep its configuration, so `bench merge` joins them.
  if (o.shard_count > 1) {
    std::vector<bench::BenchTask> mine;
    for (std::size_t i = 0; i < suite.tasks.size(); ++i)
      if (static_cast<int>(i % o.shard_count) == o.shard_index) mine.push_back(suite.tasks[i]);
    suite.tasks = std::move(mine);
  }
  // Fail fast on a bad start/goal instead of recording it once per planner and seed.
  for (const auto& t : suite.tasks) {
    const std::string what =
        "problem " + std::to_string(t.problem) + " of world " + std::to_string(t.world);
    check_query_state(*t.world_data, t.start, what + ": start");
    check_query_state(*t.world_data, t.goal, what + ": goal");
  }
  bench::RunOptions opt;
  opt.out_dir = out;
  opt.jobs = jobs;
  opt.isolate = !o.in_process;
  opt.progress = !o.quiet;
  const Json worlds_by_system = suite.config.at("conditions").at("worlds");
  const int save_plans = o.save_plans;
  // Concurrent runs share the cores: each learned planner steers on its share of them.
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int threads_per_run = std::max(1, cores / std::max(1, jobs));
  const bench::RunFn fn = [worlds_by_system, save_plans, out,
                           threads_per_run](const bench::BenchTask& t) {
    PlanQuery q;
    q.threads = threads_per_run;
    q.world = t.world_data;
    q.start = t.start;
    q.goal = t.goal;
    q.termination = t.termination;
    q.seed = t.seed;
    q.params = t.params;
    PlanResult r = run_planner(t.planner, q);
    if (r.solved && t.problem < save_plans) {
      char name[160];
      std::snprintf(name, sizeof name, "%s_%s_w%02d_p%05d_s%llu.json", t.system.c_str(),
                    t.planner.c_str(), t.world, t.problem, static_cast<unsigned long long>(t.seed));
      const std::string world_path =
          world_base(worlds_by_system.at(t.system).get<std::string>(), t.world) + ".json";
      fs::create_directories(fs::path(out) / "plans");
      save_plan(
          (fs::path(out) / "plans" / name).string(),
          make_plan(t.system, *t.world_data, world_path, t.start, t.goal, r, t.planner, t.seed));
    }
    return r;
  };
  return bench::run_bench(suite.config, suite.tasks, fn, opt);
}

// Runs that ended in an error are not results: the command exits 1 and names the first one
// (a resume runs them again).
void print_errors(const std::vector<bench::BenchRow>& rows) {
  int errors = 0;
  const bench::BenchRow* first = nullptr;
  for (const auto& r : rows)
    if (!r.error.empty()) {
      if (!first) first = &r;
      ++errors;
    }
  if (!errors) return;
  const std::string what = first->error.substr(0, first->error.find('\n'));
  std::fprintf(stderr,
               "mpcmpnet: error: %d runs ended in an error; first: %s %s world %d problem %d seed "
               "%llu: %s\n",
               errors, first->system.c_str(), first->planner.c_str(), first->world, first->problem,
               static_cast<unsigned long long>(first->seed), what.c_str());
  exit_code = 1;
}

std::string first_line_of(const char* command) {
  std::string s;
  if (FILE* p = ::popen(command, "r")) {
    char buf[256];
    if (std::fgets(buf, sizeof buf, p)) s = buf;
    ::pclose(p);
  }
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  return s;
}

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      return colon == std::string::npos ? line : line.substr(colon + 2);
    }
  return "unknown";
}

// `bench --suite NAME`: every (system, planner) part of the suite in OUT/<system>/<planner>,
// skipping (and saying so) systems without a test set and learned planners without a model.
void run_suite(BenchCli& o, CLI::App* c) {
  std::vector<std::string> systems =
      o.systems.empty() ? systems_in_study_order() : split_names(o.systems);
  for (const auto& s : systems)
    if (!is_known_system(s)) fail("--systems", "unknown system '" + s + "'");
  std::vector<std::string> only;
  if (c->count("--planners"))
    for (const auto& p : split_names(o.planners)) {
      check_planner_name(p);
      only.push_back(p);
    }
  std::vector<std::string> skipped;
  std::vector<bench::SuitePart> parts;
  for (auto& part : bench::make_suite(o.suite, systems, bench::SuiteRoots{})) {
    const std::string& ds = part.spec.datasets.at(0);
    if (!only.empty() && std::find(only.begin(), only.end(), part.planner) == only.end()) continue;
    if (!fs::exists(fs::path(ds) / "config.json") ||
        !fs::is_directory(fs::path(ds) / "records" / "test")) {
      const std::string why = part.system + ": no expert test set in " + ds;
      if (std::find(skipped.begin(), skipped.end(), why) == skipped.end()) skipped.push_back(why);
      continue;
    }
    if (!is_known_planner(part.planner)) {
      skipped.push_back(part.system + " " + part.planner + ": planner not built in");
      continue;
    }
    if (is_learned(part.planner) && !shipped_model_exists(part.system)) {
      skipped.push_back(part.system + " " + part.planner + ": no trained model models/" +
                        part.system);
      continue;
    }
    if (c->count("--time-limit")) part.spec.time_limit_s = o.time_limit;
    if (c->count("--jobs") || part.jobs == 0) part.jobs = o.jobs;
    parts.push_back(std::move(part));
  }
  for (const auto& s : skipped) std::printf("skipped %s\n", s.c_str());
  if (parts.empty()) fail("--suite", "nothing to run (no system has a test set and a model)");
  if (o.save_plans == 0 && c->count("--save-plans") == 0) o.save_plans = 1;

  fs::create_directories(o.out);
  Json info = Json::object();
  info["suite"] = o.suite;
  info["command"] = command_line;
  info["commit"] = first_line_of("git rev-parse HEAD 2>/dev/null");
  info["host"] = first_line_of("hostname 2>/dev/null");
  info["cpu"] = cpu_model();
  info["cores"] = static_cast<int>(std::thread::hardware_concurrency());
  info["date"] = first_line_of("date -u +%Y-%m-%dT%H:%M:%SZ");
  Json jparts = Json::array();
  for (const auto& p : parts)
    jparts.push_back({{"system", p.system},
                      {"planner", p.planner},
                      {"folder", p.subdir},
                      {"time_limit_s", p.spec.time_limit_s},
                      {"jobs", p.jobs},
                      {"mode", p.spec.anytime ? "anytime, stop at reference" : "first solution"}});
  info["parts"] = jparts;
  info["skipped"] = skipped;
  // A resumed or partial re-run keeps what earlier invocations recorded: their commands and
  // commits (one line each) and their parts, so the report states every condition it shows.
  const fs::path suite_json = fs::path(o.out) / "suite.json";
  if (fs::exists(suite_json)) {
    const Json old = read_json_file(suite_json.string());
    if (old.value("suite", std::string()) != o.suite)
      fail(suite_json.string(),
           "holds suite '" + old.value("suite", std::string()) + "', not '" + o.suite + "'");
    auto join = [&](const char* key) {
      const std::string before = old.value(key, std::string()), now = info[key].get<std::string>();
      if (before.empty() || before == now) return;
      bool seen = false;
      std::istringstream lines(before);
      for (std::string line; std::getline(lines, line);) seen |= line == now;
      info[key] = seen ? before : before + "\n" + now;
    };
    join("command");
    join("commit");
    Json merged = old.value("parts", Json::array());
    for (const auto& p : jparts) {
      bool replaced = false;
      for (auto& q : merged)
        if (q.value("folder", std::string()) == p.at("folder").get<std::string>())
          q = p, replaced = true;
      if (!replaced) merged.push_back(p);
    }
    info["parts"] = merged;
    // An earlier skip ("<system>: no expert test set", "<system> mpnet-tree: no trained model …")
    // is void once this invocation ran that system or part.
    Json skipped_all = Json::array();
    for (const auto& sk : old.value("skipped", Json::array())) {
      const std::string text = sk.is_string() ? sk.get<std::string>() : std::string();
      bool void_now = false;
      for (const auto& p : parts)
        void_now |= text.rfind(p.system + ":", 0) == 0 ||
                    text.rfind(p.system + " " + p.planner + ":", 0) == 0;
      if (!void_now) skipped_all.push_back(sk);
    }
    for (const auto& sk : skipped)
      if (std::find(skipped_all.begin(), skipped_all.end(), Json(sk)) == skipped_all.end())
        skipped_all.push_back(sk);
    info["skipped"] = skipped_all;
  }
  write_file_atomic(suite_json.string(), info.dump(1) + "\n");

  std::vector<bench::BenchRow> all;
  std::map<std::string, std::vector<bench::BenchRow>> by_system;
  std::map<std::string, double> time_limits;
  double seconds = 0;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const auto& p = parts[i];
    if (!o.quiet)
      std::fprintf(stderr, "[%zu/%zu] %s %s (%s, %g s, jobs %d)\n", i + 1, parts.size(),
                   p.system.c_str(), p.planner.c_str(),
                   p.spec.anytime ? "anytime to reference" : "first solution", p.spec.time_limit_s,
                   p.jobs);
    const auto outcome = run_spec(p.spec, (fs::path(o.out) / p.subdir).string(), o, p.jobs);
    seconds += outcome.seconds;
    all.insert(all.end(), outcome.rows.begin(), outcome.rows.end());
    // For the system's combined log: the planner named by its folder (mpnet-tree@1 apart).
    for (bench::BenchRow r : outcome.rows) {
      r.planner = fs::path(p.subdir).filename().string();
      by_system[p.system].push_back(std::move(r));
      time_limits[p.system] = std::max(time_limits[p.system], p.spec.time_limit_s);
    }
  }
  // One OMPL log per system with every planner of the suite in one experiment, so that
  // ompl_benchmark_statistics.py puts them in one database (Planner Arena compares them there).
  for (const auto& [system, rows] : by_system) {
    bench::OmplLogInfo log;
    log.experiment = "mpcmpnet_" + o.suite + "_" + system;
    log.setup = info.dump(1);
    log.time_limit_s = time_limits[system];
    log.seed = rows.empty() ? 0 : rows.front().seed;
    write_file_atomic((fs::path(o.out) / system / "ompl.log").string(), bench::ompl_log(rows, log));
  }
  std::printf("suite %s: %zu runs in %zu folders (%.1f s this invocation)\n", o.suite.c_str(),
              all.size(), parts.size(), seconds);
  std::fputs(bench::format_summary(bench::summarize(all)).c_str(), stdout);
  print_errors(all);
  std::printf(
      "wrote %s/suite.json and %s/<system>/<planner>/; report: mpcmpnet report %s --out "
      "docs/RESULTS.md\n",
      o.out.c_str(), o.out.c_str(), o.out.c_str());
}

void register_bench(CLI::App& app) {
  auto* c = app.add_subcommand(
      "bench",
      "Benchmark planners over worlds x problems x seeds (resumable; see docs/BENCHMARKS.md)");
  static BenchCli o;
  c->add_option("--suite", o.suite,
                "a standard suite instead of --worlds/--planners: paper (the paper's protocol, "
                "all test problems) or quick (<= 15 min)");
  c->add_option("--systems", o.systems,
                "with --suite: comma-separated systems (default: every registered system)");
  c->add_option("--worlds", o.worlds,
                "folder(s) of world_XX.json, one per system (repeat or comma-separate)")
      ->delimiter(',');
  c->add_option("--world-ids", o.world_ids, "world ids: list and ranges, e.g. 0-9 or 0,3,5-7")
      ->capture_default_str();
  add_number(
      c, "--problems-per-world", o.problems_per_world,
      "generated problems 0..N-1 per world (problem seed 1); with --dataset: at most N per world",
      1, 1e4);
  c->add_option("--dataset", o.datasets,
                "dataset folder(s) data/<system>: use its --role records (start, goal, expert cost "
                "= reference)")
      ->delimiter(',');
  c->add_option("--role", o.role, "dataset role whose records are the problems")
      ->capture_default_str();
  c->add_option("--split", o.split,
                "with --dataset: all, or only the records `mpcmpnet train` holds out for "
                "validation (validation) or learns from (train), by its default split")
      ->capture_default_str();
  c->add_option("--planners", o.planners,
                "comma-separated planner names (with --suite: a subset of its planners)")
      ->capture_default_str();
  c->add_option("--seeds", o.seeds, "seeds: N means 1..N; or a list/ranges, e.g. 1,2 or 4-6")
      ->capture_default_str();
  add_number(c, "--time-limit", o.time_limit,
             "seconds per run (with --suite: overrides every part's limit)", 1e-6, 1e7)
      ->capture_default_str();
  c->add_flag("--anytime", o.anytime,
              "keep improving until the time limit (default: stop at the first solution)");
  add_number(
      c, "--reference-factor", o.reference_factor,
      "record the time to reach <= factor x reference cost (default: the system's, 1.2 or 1.4)", 1,
      100);
  c->add_flag("--stop-at-reference", o.stop_at_reference,
              "with --anytime: stop a run once it reaches factor x reference cost");
  add_number(c, "--jobs", o.jobs,
             "concurrent runs (with --suite: mpnet-* parts run one at a time on all cores "
             "unless --jobs is given)",
             1, 256)
      ->capture_default_str();
  c->add_option("--out", o.out, "results folder (created; an existing one is resumed)");
  c->add_option("--params", o.params,
                "planner parameters, PLANNER=JSON, e.g. 'sst={\"goal_bias\":0.05}' (repeatable)");
  add_number(c, "--save-plans", o.save_plans,
             "write the plans of solved runs on problems with id < N to OUT/plans/ (suites: 1)", 0,
             1e9);
  c->add_flag("--in-process", o.in_process,
              "run in threads of this process instead of one forked child per run (peak memory is "
              "then approximate)");
  c->add_flag("--quiet", o.quiet, "no progress bar");
  c->add_option("--shard", o.shard,
                "k/K: run every K-th run from the k-th (0-based) of this bench or suite; join the "
                "shards' folders with `bench merge`");
  auto* merge = c->add_subcommand("merge", "Join results folders (shards) of one bench or suite");
  static std::vector<std::string> merge_inputs;
  static std::string merge_out;
  merge->add_option("--inputs", merge_inputs, "results folders (shards)")->required();
  merge->add_option("--out", merge_out, "new results folder to write")->required();
  merge->callback([] {
    const bench::MergeSummary m = bench::merge_results(merge_inputs, merge_out);
    std::printf("merged %zu folders into %s: %zu folders, %zu rows\n", merge_inputs.size(),
                merge_out.c_str(), m.folders, m.rows);
  });
  c->callback([c, merge] {
    if (merge->parsed()) return;  // `bench merge` did its work
    parse_shard(o.shard, o.shard_index, o.shard_count);
    if (o.jobs < 1) fail("--jobs", "must be at least 1");
    if (!(o.time_limit > 0)) fail("--time-limit", "must be positive");
    if (o.save_plans < 0) fail("--save-plans", "must not be negative");
    if (!o.suite.empty()) {
      for (const char* flag :
           {"--worlds", "--world-ids", "--problems-per-world", "--dataset", "--role", "--split",
            "--seeds", "--anytime", "--reference-factor", "--stop-at-reference", "--params"})
        if (c->count(flag)) fail(flag, std::string("not used with --suite (the suite fixes it)"));
      if (o.out.empty()) o.out = "results/" + o.suite;
      run_suite(o, c);
      return;
    }
    if (c->count("--systems")) fail("--systems", "only with --suite");
    if (o.worlds.empty()) fail("--worlds", "required (or give --suite)");
    if (o.out.empty()) fail("--out", "required (or give --suite)");
    bench::SuiteSpec spec;
    spec.worlds_dirs = o.worlds;
    spec.world_ids = bench::parse_id_list(o.world_ids, "--world-ids");
    spec.problems_per_world = o.problems_per_world;
    spec.datasets = o.datasets;
    spec.role = o.role;
    spec.split = o.split;
    for (const auto& name : split_names(o.planners)) {
      check_planner_name(name);
      spec.planners.push_back(name);
    }
    spec.seeds = bench::parse_seeds(o.seeds, "--seeds");
    spec.time_limit_s = o.time_limit;
    spec.anytime = o.anytime;
    spec.reference_factor = o.reference_factor;
    if (o.stop_at_reference && !o.anytime) fail("--stop-at-reference", "needs --anytime");
    spec.stop_at_reference = o.stop_at_reference;
    for (const auto& p : o.params) {
      const auto eq = p.find('=');
      if (eq == std::string::npos || eq == 0)
        fail("--params", "expected PLANNER=JSON (got '" + p + "')");
      const Json j = parse_planner_params(p.substr(eq + 1), p.substr(0, eq));
      check_planner_params(p.substr(0, eq), j);
      spec.params[p.substr(0, eq)] = j;
    }
    const bench::BenchOutcome out = run_spec(spec, o.out, o, o.jobs);
    std::printf("%zu runs (%d resumed, %d run now in %.1f s), %s, time limit %g s, jobs %d%s\n",
                out.rows.size(), out.resumed, out.ran, out.seconds,
                o.anytime ? "anytime" : "first solution", o.time_limit, o.jobs,
                o.in_process ? ", in-process" : "");
    std::fputs(bench::format_summary(bench::summarize(out.rows)).c_str(), stdout);
    print_errors(out.rows);
    std::printf("wrote %s/{rows.csv,rows.jsonl,config.json,summary.txt,ompl.log}\n", o.out.c_str());
  });
}

const Registrar registrar(90, register_bench);

}  // namespace

}  // namespace mpcmpnet::cli
