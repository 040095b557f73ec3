#include "mpcmpnet/plan/plan.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "mpcmpnet/core/checked.hpp"
#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/systems/registry.hpp"

namespace mpcmpnet {

namespace {

Json segments_to_json(const std::vector<PlanSegment>& segments, double dt) {
  Json segs = Json::array();
  for (const PlanSegment& s : segments) {
    Json js;
    js["control"] = s.control;
    js["duration"] = s.duration;
    js["steps"] = dt > 0 ? std::llround(s.duration / dt) : 0;
    js["state"] = s.state;
    if (s.stage != SegmentStage::kUnknown) js["stage"] = static_cast<int>(s.stage);
    segs.push_back(js);
  }
  return segs;
}

// A list of segments (the plan's, or a tree edge's); `where` names the list in errors.
std::vector<PlanSegment> segments_from_json(const Json& segs, std::size_t nx, std::size_t nu,
                                            double dt, const std::string& where) {
  if (!segs.is_array()) fail(where, "must be a list of segments");
  std::vector<PlanSegment> out;
  out.reserve(segs.size());
  for (std::size_t k = 0; k < segs.size(); ++k) {
    const std::string w = where + ": segment " + std::to_string(k);
    PlanSegment s;
    s.control = require_number_array(require_key(segs[k], "control", w), "control", w, nu);
    s.duration = require_finite_number(require_key(segs[k], "duration", w), "duration", w);
    if (s.duration < 0) fail(w, "duration must be non-negative");
    if (s.duration > kMaxPlanSegmentSteps * dt)
      fail(w, "duration " + format_number(s.duration) + " s is more than " +
                  std::to_string(kMaxPlanSegmentSteps) + " integration steps");
    if (auto it = segs[k].find("steps"); it != segs[k].end()) {
      const double steps = require_finite_number(*it, "steps", w);
      if (steps < 0 || steps != std::floor(steps))
        fail(w, "\"steps\" must be a non-negative whole number, not " + format_number(steps));
      if (steps != static_cast<double>(std::llround(s.duration / dt)))
        fail(w, "\"steps\" is " + format_number(steps) + " but duration " +
                    format_number(s.duration) + " s is " +
                    std::to_string(std::llround(s.duration / dt)) + " steps of " +
                    format_number(dt) + " s");
    }
    s.state = require_number_array(require_key(segs[k], "state", w), "state", w, nx);
    if (auto it = segs[k].find("stage"); it != segs[k].end())
      s.stage = static_cast<SegmentStage>(json_integer(*it, w + ": \"stage\"", 1, 3));
    out.push_back(std::move(s));
  }
  return out;
}

Json tree_to_json(const PlanTree& t, double dt) {
  Json nodes = Json::array();
  for (const PlanTreeNode& n : t.nodes) {
    Json jn;
    jn["parent"] = n.parent;
    jn["cost"] = n.cost;
    jn["state"] = n.state;
    jn["edge"] = segments_to_json(n.edge, dt);
    nodes.push_back(std::move(jn));
  }
  return Json{{"nodes", std::move(nodes)}};
}

PlanTree tree_from_json(const Json& j, const std::vector<double>& start, std::size_t nx,
                        std::size_t nu, double dt, const std::string& where) {
  const std::string w = where + ": tree";
  if (!j.is_object()) fail(w, "must be an object with \"nodes\"");
  const Json& nodes = require_key(j, "nodes", w);
  if (!nodes.is_array() || nodes.empty()) fail(w, "\"nodes\" must be a non-empty list");
  PlanTree t;
  t.nodes.reserve(nodes.size());
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const std::string wn = w + ": node " + std::to_string(i);
    if (!nodes[i].is_object()) fail(wn, "must be an object");
    PlanTreeNode n;
    const auto limit = static_cast<std::int64_t>(i) - 1;
    n.parent = static_cast<int>(
        json_integer(require_key(nodes[i], "parent", wn), wn + ": \"parent\"", -1, limit));
    if ((i == 0) != (n.parent < 0))
      fail(wn, i == 0 ? "the root must have parent -1" : "only the root may have parent -1");
    n.cost = json_real(require_key(nodes[i], "cost", wn), wn + ": \"cost\"", 0);
    n.state = require_number_array(require_key(nodes[i], "state", wn), "state", wn, nx);
    n.edge = segments_from_json(require_key(nodes[i], "edge", wn), nx, nu, dt, wn + ": edge");
    if (i == 0 && (!n.edge.empty() || n.state != start))
      fail(wn, "the root must be the plan's start, with no edge");
    if (i > 0 && (n.edge.empty() || n.edge.back().state != n.state))
      fail(wn, "the edge must end at the node's state");
    t.nodes.push_back(std::move(n));
  }
  return t;
}

}  // namespace

Json plan_to_json(const Plan& p, bool inline_world) {
  Json j;
  j["format"] = kPlanFormat;
  j["system"] = p.system;
  if (inline_world && p.world)
    j["world"] = world_to_json(*p.world);
  else
    j["world"] = p.world_path;
  j["start"] = p.start;
  j["goal"] = p.goal;
  j["goal_radius"] = p.goal_radius;
  j["dt"] = p.dt;
  j["solved"] = p.solved;
  j["cost"] = p.cost;
  j["segments"] = segments_to_json(p.segments, p.dt);
  Json st;
  st["planner"] = p.stats.planner;
  st["seed"] = p.stats.seed;
  st["time_s"] = p.stats.time_s;
  if (p.stats.first_solution_time_s >= 0)
    st["first_solution_time_s"] = p.stats.first_solution_time_s;
  st["iterations"] = p.stats.iterations;
  st["tree_size"] = p.stats.tree_size;
  const auto& t = p.stats.first_solution_stage_time;
  if (std::any_of(t.begin(), t.end(), [](double x) { return x > 0; }))
    st["first_solution_stage_time_s"] = Json::array({t[1], t[2], t[3]});
  j["stats"] = st;
  if (p.tree) j["tree"] = tree_to_json(*p.tree, p.dt);
  return j;
}

Plan plan_from_json(const Json& j, const std::string& where) {
  if (!j.is_object()) fail(where, "plan must be a JSON object");
  if (auto it = j.find("format");
      it != j.end() && (!it->is_string() || it->get<std::string>() != kPlanFormat))
    fail(where, std::string("unsupported plan format (expected \"") + kPlanFormat + "\")");
  Plan p;
  const Json& sys = require_key(j, "system", where);
  if (!sys.is_string()) fail(where, "\"system\" must be a string");
  p.system = sys.get<std::string>();
  if (!is_known_system(p.system))
    fail(where, "unknown system '" + p.system + "' (expected one of: " + system_names_text() + ")");
  const auto [nx, nu, dt_default, radius_default] = visit_system(p.system, [](auto s) {
    using S = decltype(s);
    return std::tuple<std::size_t, std::size_t, double, double>(S::kStateDim, S::kControlDim,
                                                                S::kDt, S::kGoalRadius);
  });

  const Json& wj = require_key(j, "world", where);
  if (wj.is_string()) {
    p.world_path = wj.get<std::string>();
    std::string path = p.world_path;
    namespace fs = std::filesystem;
    if (!fs::exists(path)) {
      const fs::path alt = fs::path(where).parent_path() / p.world_path;
      if (fs::exists(alt)) path = alt.string();
    }
    p.world = load_world(path);
  } else if (wj.is_object()) {
    p.world = world_from_json(wj, where + " (inline world)");
  } else {
    fail(where, "\"world\" must be a path or an inline world object");
  }
  if (p.world->system != p.system)
    fail(where,
         "plan is for system '" + p.system + "' but its world is for '" + p.world->system + "'");

  p.start = require_number_array(require_key(j, "start", where), "start", where, nx);
  p.goal = require_number_array(require_key(j, "goal", where), "goal", where, nx);
  // The system decides its integration step and goal region: a plan may restate them (every
  // plan mpcmpnet writes does) but never change them, or a forged dt or radius would verify.
  const auto system_value = [&](const char* key, double value) {
    if (auto it = j.find(key); it != j.end()) {
      const double stated = require_finite_number(*it, key, where);
      if (std::fabs(stated - value) > 1e-12 * std::max(1.0, std::fabs(value)))
        fail(where, std::string("\"") + key + "\" is " + format_number(stated) + " but " +
                        p.system + "'s is " + format_number(value) +
                        " (a plan cannot change its system's " + key + ")");
    }
    return value;
  };
  p.goal_radius = system_value("goal_radius", radius_default);
  p.dt = system_value("dt", dt_default);
  if (auto it = j.find("solved"); it != j.end() && it->is_boolean()) p.solved = it->get<bool>();
  if (auto it = j.find("cost"); it != j.end()) p.cost = require_finite_number(*it, "cost", where);

  const Json& segs = require_key(j, "segments", where);
  if (!segs.is_array()) fail(where, "\"segments\" must be a list");
  p.segments = segments_from_json(segs, nx, nu, p.dt, where);
  if (auto it = j.find("stats"); it != j.end() && it->is_object()) {
    const Json& st = *it;
    p.stats.planner = st.value("planner", std::string());
    p.stats.seed = st.value("seed", std::uint64_t{0});
    p.stats.time_s = st.value("time_s", 0.0);
    p.stats.first_solution_time_s = st.value("first_solution_time_s", -1.0);
    p.stats.iterations = st.value("iterations", std::int64_t{0});
    p.stats.tree_size = st.value("tree_size", std::int64_t{0});
    if (auto t = st.find("first_solution_stage_time_s"); t != st.end()) {
      const std::string what = where + ": stats.first_solution_stage_time_s";
      if (!t->is_array() || t->size() != 3) fail(what, "must be a list of 3 durations (s)");
      for (int k = 0; k < 3; ++k)
        p.stats.first_solution_stage_time[k + 1] = json_real((*t)[k], what, 0);
    }
  }
  if (auto it = j.find("tree"); it != j.end())
    p.tree = tree_from_json(*it, p.start, nx, nu, p.dt, where);
  return p;
}

Plan load_plan(const std::string& path) {
  return plan_from_json(read_json_file(path), path);
}

void save_plan(const std::string& path, const Plan& p, bool inline_world) {
  // A plan with its search tree can hold many thousands of nodes: written without indentation.
  write_file_atomic(path, plan_to_json(p, inline_world).dump(p.tree ? -1 : 1) + "\n");
}

}  // namespace mpcmpnet
