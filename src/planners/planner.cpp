#include "mpcmpnet/planners/planner.hpp"

#include <utility>

#include "mpcmpnet/systems/registry.hpp"

namespace mpcmpnet {

Plan make_plan(const std::string& system, const World& world, const std::string& world_path,
               const std::vector<double>& start, const std::vector<double>& goal,
               double goal_radius, double dt, const PlanResult& r, const std::string& planner,
               std::uint64_t seed) {
  Plan p;
  p.system = system;
  p.world = world;
  p.world_path = world_path;
  p.start = start;
  p.goal = goal;
  p.goal_radius = goal_radius;
  p.dt = dt;
  p.solved = r.solved;
  p.segments = r.segments;
  p.cost = r.solved ? r.cost : 0.0;
  p.stats.planner = planner;
  p.stats.seed = seed;
  p.stats.time_s = r.time_s;
  p.stats.first_solution_time_s = r.first_solution_time_s;
  p.stats.iterations = r.iterations;
  p.stats.tree_size = r.tree_size;
  p.stats.first_solution_stage_time = r.first_solution_stage_time;
  p.tree = r.tree;
  return p;
}

Plan make_plan(const std::string& system, const World& world, const std::string& world_path,
               const std::vector<double>& start, const std::vector<double>& goal,
               const PlanResult& r, const std::string& planner, std::uint64_t seed) {
  const auto [dt, radius] = visit_system(system, [](auto s) {
    return std::pair<double, double>(decltype(s)::kDt, decltype(s)::kGoalRadius);
  });
  return make_plan(system, world, world_path, start, goal, radius, dt, r, planner, seed);
}

double learned_share(const std::array<double, kSegmentStages>& t) {
  const double learned =
      t[static_cast<int>(SegmentStage::kCem)] + t[static_cast<int>(SegmentStage::kShooting)];
  const double known = learned + t[static_cast<int>(SegmentStage::kSearch)];
  return known > 0 ? learned / known : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace mpcmpnet
