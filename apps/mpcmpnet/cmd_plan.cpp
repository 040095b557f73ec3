// mpcmpnet plan: one query, one plan file.
#include <cmath>
#include <cstdio>

#include "commands.hpp"
#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/plan/verify.hpp"
#include "mpcmpnet/planning/planning.hpp"
#include "mpcmpnet/problems/problems.hpp"
#include "mpcmpnet/systems/registry.hpp"

namespace mpcmpnet::cli {

namespace {

void register_plan(CLI::App& app) {
  auto* c = app.add_subcommand("plan", "Plan from a start to a goal in a world and write the plan");
  static std::string world_path, start_text, goal_text, problems_path, planner = "sst", out,
                                                                       params_text, model;
  static int problem_id = -1;
  static double time_limit = 10.0, cost_bound = 0.0;
  static std::int64_t max_iterations = 0;
  static std::uint64_t seed = 1;
  static bool anytime = false, inline_world = false, list_params = false, save_tree = false,
              markdown = false;
  static std::string list_system;
  c->add_option("--world", world_path, "world JSON (required, but for --list-params)");
  c->add_option("--start", start_text, "start state, comma-separated");
  c->add_option("--goal", goal_text, "goal state, comma-separated");
  c->add_option("--problems", problems_path, "problems .jsonl (instead of --start/--goal)");
  add_number(c, "--id", problem_id, "problem id in --problems", 0, 2147483647);
  c->add_option("--planner", planner, "planner name")->capture_default_str();
  add_number(c, "--time-limit", time_limit, "seconds", 1e-6, 1e7)->capture_default_str();
  add_number(c, "--max-iterations", max_iterations, "iteration budget (0 = none)", 0, 1e15);
  add_number(c, "--cost-bound", cost_bound, "with --anytime: stop once cost <= this (0 = none)", 0,
             1e9);
  c->add_flag("--anytime", anytime,
              "keep improving until the time limit (default: first solution)");
  add_number(c, "--seed", seed, "random seed", 0, 9.2e18)->capture_default_str();
  c->add_option("--params", params_text, "planner parameters as JSON, e.g. '{\"goal_bias\":0.05}'");
  c->add_option(
      "--model", model,
      "learned planners: model folder or TorchScript file (default: shipped models/<system>)");
  c->add_option("--out", out, "plan JSON to write");
  c->add_flag("--inline-world", inline_world, "embed the world in the plan file");
  c->add_flag("--save-tree", save_tree,
              "also write the planner's final search tree into the plan file (for render "
              "--tree; docs/FORMATS.md)");
  c->add_flag("--list-params", list_params,
              "print --planner's parameters (type, range, default on the system of --world or "
              "--system, what it does), then exit");
  c->add_option("--system", list_system, "with --list-params: the system (instead of --world)");
  c->add_flag("--markdown", markdown,
              "with --list-params: one markdown table with the defaults of every system (the "
              "parameter reference of docs/PLANNERS.md)");
  c->callback([] {
    if (list_params) {
      if (markdown) {
        std::fputs(parameter_reference_markdown(planner).c_str(), stdout);
        return;
      }
      if (list_system.empty() && world_path.empty())
        fail("--list-params", "give --world or --system (or --markdown for every system)");
      const std::string system = list_system.empty() ? load_world(world_path).system : list_system;
      if (!is_known_system(system)) fail("--system", "unknown system '" + system + "'");
      for (const ParamInfo& p : planner_parameters(planner, system))
        std::printf("%-24s %-13s %-17s %-14s %s\n", p.key.c_str(), p.type.c_str(),
                    param_range_text(p).c_str(), p.default_value.dump().c_str(), p.doc.c_str());
      return;
    }
    if (world_path.empty()) fail("--world", "required: the world JSON to plan in");
    const World w = load_world(world_path);
    PlanQuery q;
    q.world = &w;
    if (!problems_path.empty()) {
      if (!start_text.empty() || !goal_text.empty())
        fail("plan", "give either --problems/--id or --start/--goal, not both");
      if (problem_id < 0) fail("--id", "required with --problems");
      bool found = false;
      for (const Problem& p : load_problems(problems_path, w.system))
        if (p.id == problem_id) {
          q.start = p.start;
          q.goal = p.goal;
          found = true;
        }
      if (!found) fail(problems_path, "no problem with id " + std::to_string(problem_id));
    } else {
      if (start_text.empty() || goal_text.empty())
        fail("plan", "give --start and --goal (or --problems and --id)");
      q.start = parse_numbers(start_text, "--start");
      q.goal = parse_numbers(goal_text, "--goal");
    }
    q.termination.time_limit_s = time_limit;
    q.termination.max_iterations = max_iterations;
    q.termination.stop_at_first_solution = !anytime;
    q.termination.cost_bound = cost_bound;
    q.seed = seed;
    q.model = model;
    q.params = parse_planner_params(params_text);
    if (save_tree && out.empty()) fail("--save-tree", "needs --out (the plan file to carry it)");
    q.termination.return_tree = save_tree;
    const PlanResult r = run_planner(planner, q);
    if (save_tree && !r.tree)
      fail("--save-tree", "planner '" + planner +
                              "' does not return its search tree (sst, "
                              "mpnet-tree, mpnet-path and their variants do)");
    const Plan plan = make_plan(w.system, w, world_path, q.start, q.goal, r, planner, seed);
    if (!out.empty()) save_plan(out, plan, inline_world);
    if (r.solved) {
      std::printf(
          "solved  planner=%s  time=%.4f s  first_solution=%.4f s  cost=%.3f s  segments=%zu  "
          "iterations=%lld  tree=%lld\n",
          planner.c_str(), r.time_s, r.first_solution_time_s, r.cost, r.segments.size(),
          static_cast<long long>(r.iterations), static_cast<long long>(r.tree_size));
      // Where the first solution came from, for the planners that record stages.
      const auto& t = r.first_solution_stage_time;
      if (const double share = learned_share(t); std::isfinite(share))
        std::printf(
            "first solution by stage: %.3f s CEM, %.3f s shooting, %.3f s search "
            "(learned share %.2f)\n",
            t[1], t[2], t[3], share);
      const VerifyResult v = verify_plan(plan);
      if (!v.valid) {
        std::fprintf(stderr, "mpcmpnet: internal error: the plan does not verify: %s\n",
                     v.message.c_str());
        exit_code = 3;
      }
    } else {
      std::printf("no solution  planner=%s  time=%.4f s  iterations=%lld  tree=%lld\n",
                  planner.c_str(), r.time_s, static_cast<long long>(r.iterations),
                  static_cast<long long>(r.tree_size));
      exit_code = 1;
    }
    if (!out.empty()) std::printf("wrote %s\n", out.c_str());
  });
}

const Registrar registrar(50, register_plan);

}  // namespace

}  // namespace mpcmpnet::cli
