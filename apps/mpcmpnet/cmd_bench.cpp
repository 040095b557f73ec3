// mpcmpnet bench: worlds × problems × planners × seeds → rows.csv / rows.jsonl, a summary table
// and an OMPL benchmark log (docs/BENCHMARKS.md).
#include <algorithm>
#include <cstdio>
#include <sstream>

#include "commands.hpp"
#include "mpcmpnet/bench/bench.hpp"
#include "mpcmpnet/core/error.hpp"
#include "planning.hpp"

namespace mpcmpnet::cli {

namespace {

void register_bench(CLI::App& app) {
  auto* c = app.add_subcommand(
      "bench", "Benchmark planners over worlds x problems x seeds (resumable; see docs/BENCHMARKS.md)");
  static std::vector<std::string> worlds, datasets, params;
  static std::string world_ids = "0-9", planners = "sst", seeds = "1", role = "test", out;
  static int problems_per_world = 0, jobs = 2;
  static double time_limit = 10.0, reference_factor = 0.0;
  static bool anytime = false, stop_at_reference = false, in_process = false, quiet = false;
  c->add_option("--worlds", worlds, "folder(s) of world_XX.json, one per system (repeat or comma-separate)")
      ->required()
      ->delimiter(',');
  c->add_option("--world-ids", world_ids, "world ids: list and ranges, e.g. 0-9 or 0,3,5-7")
      ->capture_default_str();
  c->add_option("--problems-per-world", problems_per_world,
                "generated problems 0..N-1 per world (problem seed 1); with --dataset: at most N per world");
  c->add_option("--dataset", datasets,
                "dataset folder(s) data/<system>: use its --role records (start, goal, expert cost = reference)")
      ->delimiter(',');
  c->add_option("--role", role, "dataset role whose records are the problems")->capture_default_str();
  c->add_option("--planners", planners, "comma-separated planner names")->capture_default_str();
  c->add_option("--seeds", seeds, "seeds: N means 1..N; or a list/ranges, e.g. 1,2 or 4-6")
      ->capture_default_str();
  c->add_option("--time-limit", time_limit, "seconds per run")->capture_default_str();
  c->add_flag("--anytime", anytime, "keep improving until the time limit (default: stop at the first solution)");
  c->add_option("--reference-factor", reference_factor,
                "record the time to reach <= factor x reference cost (default: 1.2, quadrotor 1.4)");
  c->add_flag("--stop-at-reference", stop_at_reference,
              "with --anytime: stop a run once it reaches factor x reference cost");
  c->add_option("--jobs", jobs, "concurrent runs, each single-threaded")->capture_default_str();
  c->add_option("--out", out, "results folder (created; an existing one is resumed)")->required();
  c->add_option("--params", params, "planner parameters, PLANNER=JSON, e.g. 'sst={\"goal_bias\":0.05}' (repeatable)");
  c->add_flag("--in-process", in_process,
              "run in threads of this process instead of one forked child per run (peak memory is then approximate)");
  c->add_flag("--quiet", quiet, "no progress bar");
  c->callback([] {
    bench::SuiteSpec spec;
    spec.worlds_dirs = worlds;
    spec.world_ids = bench::parse_id_list(world_ids, "--world-ids");
    spec.problems_per_world = problems_per_world;
    spec.datasets = datasets;
    spec.role = role;
    {
      std::string s = planners;
      for (char& ch : s)
        if (ch == ',') ch = ' ';
      std::istringstream in(s);
      std::string name;
      while (in >> name) {
        if (!is_known_planner(name)) {
          std::string known;
          for (const auto& n : planner_names()) known += (known.empty() ? "" : ", ") + n;
          fail("--planners", "unknown planner '" + name + "' (known: " + known + ")");
        }
        if (std::find(spec.planners.begin(), spec.planners.end(), name) == spec.planners.end())
          spec.planners.push_back(name);
      }
    }
    spec.seeds = bench::parse_seeds(seeds, "--seeds");
    if (!(time_limit > 0)) fail("--time-limit", "must be positive");
    spec.time_limit_s = time_limit;
    spec.anytime = anytime;
    spec.reference_factor = reference_factor;
    if (stop_at_reference && !anytime) fail("--stop-at-reference", "needs --anytime");
    spec.stop_at_reference = stop_at_reference;
    for (const auto& p : params) {
      const auto eq = p.find('=');
      if (eq == std::string::npos || eq == 0) fail("--params", "expected PLANNER=JSON (got '" + p + "')");
      Json j;
      try {
        j = Json::parse(p.substr(eq + 1));
      } catch (const std::exception& e) {
        fail("--params", std::string("malformed JSON for ") + p.substr(0, eq) + ": " + e.what());
      }
      if (!j.is_object()) fail("--params", p.substr(0, eq) + ": must be a JSON object");
      spec.params[p.substr(0, eq)] = j;
    }
    if (jobs < 1) fail("--jobs", "must be at least 1");

    const bench::Suite suite = bench::build_suite(spec);
    // Fail fast on a bad start/goal instead of recording it once per planner and seed.
    for (const auto& t : suite.tasks) {
      check_query_state(*t.world_data, t.start, "problem " + std::to_string(t.problem) + " of world " +
                                                    std::to_string(t.world) + ": start");
      check_query_state(*t.world_data, t.goal, "problem " + std::to_string(t.problem) + " of world " +
                                                   std::to_string(t.world) + ": goal");
    }
    bench::RunOptions opt;
    opt.out_dir = out;
    opt.jobs = jobs;
    opt.isolate = !in_process;
    opt.progress = !quiet;
    const bench::RunFn fn = [](const bench::BenchTask& t) {
      PlanQuery q;
      q.world = t.world_data;
      q.start = t.start;
      q.goal = t.goal;
      q.termination = t.termination;
      q.seed = t.seed;
      q.params = t.params;
      return run_planner(t.planner, q);
    };
    const bench::BenchOutcome o = bench::run_bench(suite.config, suite.tasks, fn, opt);
    std::printf("%zu runs (%d resumed, %d run now in %.1f s), %s, time limit %g s, jobs %d%s\n",
                o.rows.size(), o.resumed, o.ran, o.seconds, anytime ? "anytime" : "first solution",
                time_limit, jobs, in_process ? ", in-process" : "");
    std::fputs(bench::format_summary(bench::summarize(o.rows)).c_str(), stdout);
    int errors = 0;
    for (const auto& r : o.rows)
      if (!r.error.empty()) ++errors;
    if (errors) std::printf("%d runs ended in an error (see the error column)\n", errors);
    std::printf("wrote %s/{rows.csv,rows.jsonl,config.json,summary.txt,ompl.log}\n", out.c_str());
  });
}

const Registrar registrar(90, register_bench);

}  // namespace

}  // namespace mpcmpnet::cli
