#pragma once
// The plan file format (docs/FORMATS.md): an executable sequence of constant-control segments
// from a start, with the recorded state at every segment end, plus the planner's statistics.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "mpcmpnet/core/io.hpp"
#include "mpcmpnet/world/world.hpp"

namespace mpcmpnet {

inline constexpr const char* kPlanFormat = "mpcmpnet-plan-v1";
// A segment longer than this is refused when read and when verified (it bounds the replay).
inline constexpr long long kMaxPlanSegmentSteps = 100'000'000;

// The planner stage that made a segment (docs/PLANNERS.md, "Which stage made a plan"): CEM or
// random shooting towards learned targets (stages 1 and 2), or search: SST's random controls
// (stage 3, and every edge of SST). Unknown: planners that do not say (OMPL's), plans without it.
enum class SegmentStage : int { kUnknown = 0, kCem = 1, kShooting = 2, kSearch = 3 };
inline constexpr int kSegmentStages = 4;  // SegmentStage values, kUnknown included

struct PlanSegment {
  std::vector<double> control;
  double duration = 0;        // seconds; a whole number of integration steps
  std::vector<double> state;  // state at the end of the segment
  SegmentStage stage = SegmentStage::kUnknown;
};

// A planner's search tree, saved with a plan on request (`plan --save-tree`) and drawn by
// `render --tree`. Node 0 is the start; every other node has a parent earlier in the list and
// the edge from it: constant-control segments whose last state is the node's.
struct PlanTreeNode {
  int parent = -1;
  double cost = 0;  // seconds from the start
  std::vector<double> state;
  std::vector<PlanSegment> edge;
};

struct PlanTree {
  std::vector<PlanTreeNode> nodes;
};

struct PlannerStats {
  std::string planner;
  std::uint64_t seed = 0;
  double time_s = 0;
  double first_solution_time_s = -1;
  std::int64_t iterations = 0;
  std::int64_t tree_size = 0;
  // Seconds of the first solution's duration made in each stage (by SegmentStage; all zero when
  // not recorded). The first solution found, which polishing or the improvement may replace.
  std::array<double, kSegmentStages> first_solution_stage_time{};
};

struct Plan {
  std::string system;
  std::string world_path;      // empty when the world is inline
  std::optional<World> world;  // resolved world (inline or loaded from world_path)
  std::vector<double> start, goal;
  double goal_radius = 0;
  double dt = 0;
  std::vector<PlanSegment> segments;
  double cost = 0;  // sum of durations
  bool solved = false;
  PlannerStats stats;
  std::optional<PlanTree> tree;  // the search tree, when the plan was made to carry it
};

Json plan_to_json(const Plan& p, bool inline_world);
// Parses and validates shapes against the system; resolves a world path relative to the plan
// file's folder when it is not found as given.
Plan plan_from_json(const Json& j, const std::string& where);
Plan load_plan(const std::string& path);
void save_plan(const std::string& path, const Plan& p, bool inline_world = false);

}  // namespace mpcmpnet
