// mpcmpnet demo: the main job on an embedded default — plan a shipped problem, verify the
// plan, write it and its picture. Needs no input files.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "commands.hpp"
#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/data/expert.hpp"
#include "mpcmpnet/plan/verify.hpp"
#include "mpcmpnet/planning/planning.hpp"
#include "mpcmpnet/problems/problems.hpp"
#include "mpcmpnet/systems/registry.hpp"
#include "mpcmpnet/viz/render.hpp"
#include "mpcmpnet/world/generate.hpp"

namespace mpcmpnet::cli {

namespace {

// The demo's default problem: the first test problem of world w that the expert solved (its
// record in the shipped dataset, data/<system>/records/test/wXX.jsonl), so the plan has a reference
// cost; without the dataset, the world's first generated problem.
Problem expert_solved_problem(const World& w, double& expert_cost) {
  const std::string dir = (std::filesystem::path("data") / w.system).string();
  std::error_code ec;
  if (std::filesystem::is_directory(std::filesystem::path(dir) / "records", ec))
    for (const Json& r : load_world_records(dir, "test", w.id)) {
      if (!r.value("solved", false)) continue;
      Problem p;
      p.id = r.at("problem").get<int>();
      p.start = r.at("start").get<std::vector<double>>();
      p.goal = r.at("goal").get<std::vector<double>>();
      expert_cost = r.at("cost").get<double>();
      return p;
    }
  return generate_problems(w, 1, kDefaultProblemSeed).front();
}

void register_demo(CLI::App& app) {
  auto* c = app.add_subcommand(
      "demo",
      "Plan a shipped problem (world 0 of the first system) and write the plan and its picture");
  static std::string out = "demo", system = kSystemNames[0], planner = "auto";
  static int world_id = 0, problem_id = -1;
  static double time_limit = 30;
  static std::uint64_t seed = 1;
  static bool png = false;
  c->add_option("--out", out, "output folder")->capture_default_str();
  c->add_flag("--png", png, "also write plan.png (rsvg-convert; adds about a third of a second)");
  c->add_option("--system", system, "system")->capture_default_str();
  add_number(c, "--world-id", world_id, "standard world id (0-11)", 0, 11)->capture_default_str();
  add_number(c, "--problem", problem_id,
             "id among the world's generated problems (default: the first test problem of the "
             "world the expert solved, from data/<system>/records)",
             0, 1e4);
  c->add_option("--planner", planner, "planner (auto: mpnet-tree with the shipped model, else sst)")
      ->capture_default_str();
  add_number(c, "--time-limit", time_limit, "seconds", 1e-6, 1e7)->capture_default_str();
  add_number(c, "--seed", seed, "seed", 0, 9.2e18)->capture_default_str();
  c->callback([] {
    namespace fs = std::filesystem;
    fs::create_directories(out);
    const World w = generate_world(system, world_id);  // the shipped worlds are these, bit for bit
    const std::string world_path = (fs::path(out) / "world.json").string();
    save_world(world_path, w);
    double expert_cost = -1;
    Problem p;
    if (problem_id >= 0) {
      p = generate_problems(w, problem_id + 1, kDefaultProblemSeed)[problem_id];
    } else {
      p = expert_solved_problem(w, expert_cost);
      problem_id = p.id;
    }
    if (planner == "auto") planner = shipped_model_exists(system) ? "mpnet-tree" : "sst";
    PlanQuery q;
    q.world = &w;
    q.start = p.start;
    q.goal = p.goal;
    q.termination.time_limit_s = time_limit;
    q.seed = seed;
    const PlanResult r = run_planner(planner, q);
    const Plan plan = make_plan(system, w, "world.json", p.start, p.goal, r, planner, seed);
    const std::string plan_path = (fs::path(out) / "plan.json").string();
    save_plan(plan_path, plan);
    if (!r.solved) {
      std::printf("%s: no solution within %.1f s\n", planner.c_str(), time_limit);
      exit_code = 1;
      return;
    }
    const VerifyResult v = verify_plan(plan);
    std::printf("%s %s world %d problem %d: solved in %.3f s, cost %.2f s, %zu segments\n",
                planner.c_str(), system.c_str(), world_id, problem_id, r.time_s, r.cost,
                r.segments.size());
    std::printf("verify: %s\n", v.message.c_str());
    if (expert_cost > 0)
      std::printf("the expert's cost on this problem: %.2f s (this plan: %.2f ×)\n", expert_cost,
                  r.cost / expert_cost);
    if (!v.valid) exit_code = 1;
    RenderOptions o;
    o.title = planner + " — " + system + ", world " + std::to_string(world_id) + ", problem " +
              std::to_string(problem_id);
    const std::string svg = (fs::path(out) / "plan.svg").string();
    render_to_file(w, &plan, svg, o);
    std::printf("wrote %s, %s", plan_path.c_str(), svg.c_str());
    if (png) {
      const std::string png_path = (fs::path(out) / "plan.png").string();
      render_to_file(w, &plan, png_path, o);
      std::printf(", %s", png_path.c_str());
    }
    std::printf("\n");
  });
}

const Registrar registrar(10, register_demo);

}  // namespace

}  // namespace mpcmpnet::cli
