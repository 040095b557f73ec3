// A program built against mpcmpnet: plans a shipped problem with SST and verifies the plan.
#include <cstdio>

#include "mpcmpnet/plan/verify.hpp"
#include "mpcmpnet/planning/planning.hpp"
#include "mpcmpnet/problems/problems.hpp"
#include "mpcmpnet/version.hpp"
#include "mpcmpnet/world/generate.hpp"

int main() {
  using namespace mpcmpnet;
  const World w = generate_world("acrobot", 0);
  const Problem p = generate_problems(w, 1, 1).front();
  PlanQuery q;
  q.world = &w;
  q.start = p.start;
  q.goal = p.goal;
  q.termination.time_limit_s = 20;
  const PlanResult r = run_planner("sst", q);
  const VerifyResult v = verify_plan(make_plan(w.system, w, "", p.start, p.goal, r, "sst", 1));
  std::printf("mpcmpnet %s: %s, %s\n", kVersion, r.solved ? "solved" : "unsolved",
              v.message.c_str());
  return r.solved && v.valid ? 0 : 1;
}
