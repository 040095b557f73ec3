#pragma once
// Planner names → implementations: the one place that knows every planner, used by the CLI
// (`plan`, `bench`, `demo`, `evaluate`), the Python module and library users
// (mpcmpnet::mpcmpnet). Which planners exist depends on the build: MPCMPNET_HAVE_NN (the learned
// ones) and MPCMPNET_HAVE_OMPL (OMPL's), set by this library's CMake target.
#include <functional>
#include <string>
#include <vector>

#include "mpcmpnet/core/io.hpp"
#include "mpcmpnet/planners/planner.hpp"
#include "mpcmpnet/world/world.hpp"

namespace mpcmpnet {
struct MpnetSettings;  // planners/mpnet.hpp (learned_planner_settings' result)
}

namespace mpcmpnet {

struct PlanQuery {
  const World* world = nullptr;
  std::vector<double> start, goal;
  Termination termination;
  std::uint64_t seed = 1;
  Json params = Json::object();  // planner-specific settings (e.g. {"min_steps": 5})
  std::string model;             // learned planners: model folder or TorchScript file
                                 // ("" = the shipped models/<system>)
  // Learned planners' steering threads when params has no "threads" (0 = all cores; the bench
  // gives each of its concurrent runs a share).
  int threads = 0;
};

// The model a learned planner uses for `system`: `requested` if given, else the shipped
// models/<system> (looked up in the working directory, then next to the executable). Fails
// with a clear message when there is none.
std::string resolve_model_path(const std::string& system, const std::string& requested);
bool shipped_model_exists(const std::string& system);

std::vector<std::string> planner_names();
bool is_known_planner(const std::string& name);
PlanResult run_planner(const std::string& name, const PlanQuery& q);

// Planner parameters from their --params text: a JSON object, else fails with one line naming
// `what` (e.g. the planner, for bench's PLANNER=JSON) and what is wrong. "" gives {}.
Json parse_planner_params(const std::string& text, const std::string& what = "");

// Every key of `params` must be a parameter `planner` reads: a misspelt one would otherwise be
// ignored silently. Fails naming the key and listing the known ones.
void check_planner_params(const std::string& planner, const Json& params);

// Every parameter `planner` declares, in the order it reads them: type, accepted range, the
// default on `system` (the shipped defaults, presets included) and one line of doc. Backs
// `plan --list-params`, the generated reference in docs/PLANNERS.md and OMPL's ParamSet view of
// our planners (ompl/mpnet_planner.hpp).
std::vector<ParamInfo> planner_parameters(const std::string& planner, const std::string& system);
// "[lo, hi]" for a ranged parameter, "-" otherwise.
std::string param_range_text(const ParamInfo& p);
// The planner's parameter reference as one markdown table: key, type, range, the default on
// every system, meaning (docs/PLANNERS.md is generated from it).
std::string parameter_reference_markdown(const std::string& planner);
// The same as {key: default}, e.g. {"goal_bias": 0.05, "min_steps": 5, …}.
Json planner_parameter_defaults(const std::string& planner, const std::string& system);

#ifdef MPCMPNET_HAVE_NN
// The settings `planner` (mpnet-path, mpnet-path-nod or mpnet-tree) plans with on `system`:
// the system's defaults with `params` (the keys of --params) on top; bad keys fail as in plan.
MpnetSettings learned_planner_settings(const std::string& system, const std::string& planner,
                                       const Json& params);
#endif

// Checks a start or goal for the world's system: dimension, finite, in bounds, collision-free.
// `what` is "start" or "goal"; errors name it and say what is wrong.
void check_query_state(const World& w, const std::vector<double>& x, const std::string& what);

}  // namespace mpcmpnet
