#include "planning.hpp"

#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/planners/sst.hpp"
#include "mpcmpnet/systems/registry.hpp"
#ifdef MPCMPNET_HAVE_OMPL
#include "mpcmpnet/ompl/ompl_planners.hpp"
#endif

namespace mpcmpnet::cli {

namespace {

template <class T>
T param_or(const Json& p, const char* key, T fallback) {
  auto it = p.find(key);
  if (it == p.end()) return fallback;
  try {
    return it->get<T>();
  } catch (const std::exception&) {
    fail("planner parameter", std::string("\"") + key + "\" has the wrong type");
  }
}

template <System S>
typename S::State to_state(const std::vector<double>& v) {
  typename S::State x;
  for (int i = 0; i < S::kStateDim; ++i) x[i] = v[i];
  return x;
}

}  // namespace

std::vector<std::string> planner_names() {
  std::vector<std::string> names = {"sst"};
#ifdef MPCMPNET_HAVE_OMPL
  names.push_back("ompl-sst");
  names.push_back("ompl-rrt");
#endif
  return names;
}

bool is_known_planner(const std::string& name) {
  for (const auto& n : planner_names())
    if (n == name) return true;
  return false;
}

void check_query_state(const World& w, const std::vector<double>& x, const std::string& what) {
  visit_system(w.system, [&](auto s) {
    using S = decltype(s);
    if (x.size() != static_cast<std::size_t>(S::kStateDim))
      fail(what, "has " + std::to_string(x.size()) + " entries, " + w.system + " states have " +
                     std::to_string(S::kStateDim));
    for (double v : x)
      if (!std::isfinite(v)) fail(what, "has a non-finite entry");
    const auto st = to_state<S>(x);
    if (!S::in_bounds(st))
      fail(what, format_vector(st.data(), S::kStateDim) + " is outside the " + w.system +
                     " state bounds");
    if (S::collides(st, w))
      fail(what, format_vector(st.data(), S::kStateDim) + " is in collision in " +
                     (w.source_path.empty() ? std::string("the world") : w.source_path));
  });
}

PlanResult run_planner(const std::string& name, const PlanQuery& q) {
  if (!q.world) fail("planner", "no world");
  if (!is_known_planner(name)) {
    std::string known;
    for (const auto& n : planner_names()) known += (known.empty() ? "" : ", ") + n;
    fail("--planner", "unknown planner '" + name + "' (known: " + known + ")");
  }
  if (!(q.termination.time_limit_s > 0))
    fail("--time-limit", "must be positive (got " + std::to_string(q.termination.time_limit_s) + ")");
  check_query_state(*q.world, q.start, "start");
  check_query_state(*q.world, q.goal, "goal");
  if (name == "sst") {
    SstSettings s;
    s.min_steps = param_or(q.params, "min_steps", -1);
    s.max_steps = param_or(q.params, "max_steps", -1);
    s.delta_near = param_or(q.params, "delta_near", -1.0);
    s.delta_drain = param_or(q.params, "delta_drain", -1.0);
    s.goal_bias = param_or(q.params, "goal_bias", 0.0);
    return visit_system(q.world->system, [&](auto sys) {
      using S = decltype(sys);
      return solve_sst<S>(*q.world, to_state<S>(q.start), to_state<S>(q.goal), q.termination,
                          q.seed, s);
    });
  }
#ifdef MPCMPNET_HAVE_OMPL
  if (name == "ompl-sst" || name == "ompl-rrt") {
    OmplSettings s;
    s.min_steps = param_or(q.params, "min_steps", -1);
    s.max_steps = param_or(q.params, "max_steps", -1);
    s.delta_near = param_or(q.params, "delta_near", -1.0);
    s.delta_drain = param_or(q.params, "delta_drain", -1.0);
    s.goal_bias = param_or(q.params, "goal_bias", s.goal_bias);
    return solve_ompl(name, *q.world, q.start, q.goal, q.termination, q.seed, s);
  }
#endif
  std::string known;
  for (const auto& n : planner_names()) known += (known.empty() ? "" : ", ") + n;
  fail("--planner", "unknown planner '" + name + "' (known: " + known + ")");
}

}  // namespace mpcmpnet::cli
