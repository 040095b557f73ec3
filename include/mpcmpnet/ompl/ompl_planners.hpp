#pragma once
// OMPL baselines (control-based SST and RRT) solving exactly our problems: same state bounds,
// validity, Euler propagation, metric, goal radius and time-to-reach cost. No OMPL types here,
// so the CLI can include this header without OMPL's; the adapters live in src/ompl/.
#include <cstdint>
#include <string>
#include <vector>

#include "mpcmpnet/planners/planner.hpp"
#include "mpcmpnet/world/world.hpp"

namespace mpcmpnet {

inline constexpr const char* kOmplPlannerNames[] = {"ompl-sst", "ompl-rrt"};

struct OmplSettings {
  // -1 = the system's SST defaults (S::kSstMinSteps, S::kSstMaxSteps, S::kSstDeltaNear,
  // S::kSstDeltaDrain). Steps bound the control duration of every sampled motion (both
  // planners); delta_near / delta_drain are SST's selection / pruning radii (RRT ignores them).
  int min_steps = -1, max_steps = -1;
  double delta_near = -1, delta_drain = -1;
  double goal_bias = 0.05;  // probability of sampling the goal state instead of a uniform state
};

bool is_ompl_planner(const std::string& planner);

// Solves one query with OMPL's SST ("ompl-sst") or RRT ("ompl-rrt") in ompl::control.
// - world.system selects the system; start/goal must have its state dimension (else Error).
// - Unknown planner name → Error.
// - Termination: time_limit_s (wall clock from the call; ≤ 0 = no time limit), max_iterations
//   (planner loop iterations, see below; 0 = unlimited), stop_at_first_solution, cost_bound.
//   OMPL's RRT always stops at its first solution.
// - iterations = number of iterations of the planner's main loop (each one samples a state, picks
//   a tree node, samples one control and duration and propagates it), counted by the termination
//   condition, which OMPL's SST and RRT evaluate exactly once per iteration.
// - Determinism: every random stream used (state sampler, control sampler, durations, goal bias)
//   is seeded from `seed`, per call, so repeated calls with the same seed and the same iteration
//   count give the same result, in the same process or not. Runs cut by the time limit are
//   deterministic only up to where the clock stops them; stop-at-first-solution and
//   max_iterations runs are fully repeatable.
PlanResult solve_ompl(const std::string& planner, const World& world,
                      const std::vector<double>& start, const std::vector<double>& goal,
                      const Termination& term, std::uint64_t seed,
                      const OmplSettings& settings = {});

}  // namespace mpcmpnet
