// mpcmpnet render --world W [--plan P [--tree]] --out F.svg|F.png
#include <cstdio>

#include "commands.hpp"
#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/planning/planning.hpp"
#include "mpcmpnet/viz/render.hpp"

namespace mpcmpnet::cli {

namespace {

void register_render(CLI::App& app) {
  auto* r = app.add_subcommand("render", "Draw a world, optionally with a plan, as SVG (or PNG)");
  static std::string world_path, plan_path, out, title;
  static bool no_state_panel = false, tree = false;
  r->add_option("--world", world_path, "world JSON (default: the plan's world)");
  r->add_option("--plan", plan_path, "plan JSON");
  r->add_option("--out", out, "output .svg or .png")->required();
  r->add_option("--title", title, "caption");
  r->add_flag("--no-state-panel", no_state_panel, "workspace only");
  r->add_flag("--tree", tree,
              "also draw the plan's search tree (a plan written by plan --save-tree)");
  r->callback([] {
    if (world_path.empty() && plan_path.empty()) fail("render", "give --world, --plan or both");
    std::optional<Plan> plan;
    if (!plan_path.empty()) plan = load_plan(plan_path);
    const World world = world_path.empty() ? *plan->world : load_world(world_path);
    if (plan && plan->system != world.system)
      fail(world_path,
           "world is for '" + world.system + "' but the plan is for '" + plan->system + "'");
    if (plan) {  // a plan drawn from an impossible start or to an impossible goal misleads
      check_query_state(world, plan->start, plan_path + ": start");
      check_query_state(world, plan->goal, plan_path + ": goal");
    }
    RenderOptions o;
    o.title = title;
    o.state_panel = !no_state_panel;
    o.tree = tree;
    if (tree && !plan) fail("--tree", "needs --plan (a plan written by plan --save-tree)");
    if (tree && !plan->tree)
      fail(plan_path, "the plan carries no search tree: write it with plan --save-tree");
    render_to_file(world, plan ? &*plan : nullptr, out, o);
    std::printf("wrote %s\n", out.c_str());
  });
}

const Registrar registrar(70, register_render);

}  // namespace

}  // namespace mpcmpnet::cli
