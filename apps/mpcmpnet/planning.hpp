#pragma once
// Planner names → implementations, shared by `plan`, `bench`, `data` and `demo`.
#include <functional>
#include <string>
#include <vector>

#include "mpcmpnet/core/io.hpp"
#include "mpcmpnet/planners/planner.hpp"
#include "mpcmpnet/world/world.hpp"

namespace mpcmpnet::cli {

struct PlanQuery {
  const World* world = nullptr;
  std::vector<double> start, goal;
  Termination termination;
  std::uint64_t seed = 1;
  Json params = Json::object();  // planner-specific settings (e.g. {"min_steps": 5})
};

std::vector<std::string> planner_names();
bool is_known_planner(const std::string& name);
PlanResult run_planner(const std::string& name, const PlanQuery& q);

// Checks a start or goal for the world's system: dimension, finite, in bounds, collision-free.
// `what` is "start" or "goal"; errors name it and say what is wrong.
void check_query_state(const World& w, const std::vector<double>& x, const std::string& what);

}  // namespace mpcmpnet::cli
