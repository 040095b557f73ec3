#pragma once
// What every planner takes and returns: plain structs, shared by our planners, the OMPL
// baselines, the CLI and the benchmark.
#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "mpcmpnet/plan/plan.hpp"
#include "mpcmpnet/world/world.hpp"

namespace mpcmpnet {

// When to stop: whichever comes first.
struct Termination {
  double time_limit_s = 10.0;          // wall clock, whole query
  std::int64_t max_iterations = 0;     // 0 = unlimited
  bool stop_at_first_solution = true;  // false = anytime: keep improving
  double cost_bound = 0.0;             // stop once cost ≤ bound (0 = none)
  // Also record when the cost first drops to ≤ this (e.g. 1.2 × a reference cost; 0 = none).
  double record_cost_threshold = 0.0;
  // Asked with the clock; true stops the query as the time limit would (e.g. an OMPL
  // PlannerTerminationCondition). Empty = never.
  std::function<bool()> stop_requested;
  // Not a stopping rule: asks the planner to return its final search tree (PlanResult::tree).
  // Our tree planners do; the OMPL baselines do not.
  bool return_tree = false;
};

struct CostSample {
  double time_s = 0;
  double cost = 0;
  std::int64_t iteration = 0;
};

struct PlanResult {
  bool solved = false;
  std::vector<PlanSegment> segments;  // controls, durations and end states from the start
  double cost = std::numeric_limits<double>::infinity();  // sum of durations
  double time_s = 0;                                      // total wall time of the query
  double first_solution_time_s = -1;                      // -1 = never
  double threshold_time_s = -1;  // first time cost ≤ record_cost_threshold, -1 = never
  std::int64_t iterations = 0;
  std::int64_t tree_size = 0;            // nodes in the tree at the end (active + inactive)
  std::vector<CostSample> cost_history;  // every improvement of the best solution
  // Seconds of the first solution's duration made in each stage (PlannerStats has the same).
  std::array<double, kSegmentStages> first_solution_stage_time{};
  std::optional<PlanTree> tree;  // the final tree, when Termination::return_tree asked for it
};

// One declared planner parameter (a `--params` key, an OMPL ParamSet entry): its type, the range
// the reader accepts, its default on a system and one line of what it does. `plan
// --list-params` and docs/PLANNERS.md's parameter reference are generated from these.
struct ParamInfo {
  std::string key;
  std::string type;       // bool, int, real, string, list of reals
  bool ranged = false;    // numbers: lo and hi apply
  double lo = 0, hi = 0;  // inclusive
  Json default_value;     // on the system asked for
  std::string doc;
};

// The share of a solution's duration made in the learned stages (1 and 2) among the segments
// whose stage is known; NaN when none is.
double learned_share(const std::array<double, kSegmentStages>& stage_time);

// Packs a result into the plan file format.
Plan make_plan(const std::string& system, const World& world, const std::string& world_path,
               const std::vector<double>& start, const std::vector<double>& goal,
               double goal_radius, double dt, const PlanResult& r, const std::string& planner,
               std::uint64_t seed);
// The same with the system's own goal radius and time step.
Plan make_plan(const std::string& system, const World& world, const std::string& world_path,
               const std::vector<double>& start, const std::vector<double>& goal,
               const PlanResult& r, const std::string& planner, std::uint64_t seed);

}  // namespace mpcmpnet
