#include "mpcmpnet/ompl/mpnet_planner.hpp"

#include <ompl/base/PlannerData.h>
#include <ompl/base/goals/GoalSampleableRegion.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/control/PathControl.h>
#include <ompl/control/spaces/RealVectorControlSpace.h>

#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/planning/planning.hpp"
#include "mpcmpnet/systems/registry.hpp"

namespace mpcmpnet {

namespace ob = ompl::base;
namespace oc = ompl::control;

namespace {

std::vector<double> read_state(const ob::State* s, int n) {
  const double* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
  return std::vector<double>(v, v + n);
}

void write_state(ob::State* s, const std::vector<double>& x, double steps) {
  double* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
  for (std::size_t i = 0; i < x.size(); ++i) v[i] = x[i];
  v[x.size()] = steps;
}

}  // namespace

MpcMpnetPlanner::MpcMpnetPlanner(const oc::SpaceInformationPtr& si, const World& world,
                                 const std::string& planner, const std::string& model)
    : ob::Planner(si, "mpcmpnet:" + planner), world_(world), planner_(planner), model_(model) {
  specs_.approximateSolutions = false;
  specs_.optimizingPaths = true;
  specs_.directed = true;
  // One ParamSet entry per --params key, with the planner's default on this system; values are
  // kept as JSON and checked by the same reader as `plan --params` when solve() runs.
  const Json defaults = planner_parameter_defaults(planner, world.system);
  for (auto it = defaults.begin(); it != defaults.end(); ++it) {
    const std::string key = it.key();
    const Json value = it.value();
    auto get = [this, key, value] {
      const Json& v = params_.contains(key) ? params_[key] : value;
      return v.is_string() ? v.get<std::string>() : v.dump();
    };
    auto set = [this, key, value](const std::string& text) {
      if (value.is_string()) {
        params_[key] = text;
        return;
      }
      Json v = Json::parse(text == "True" || text == "False" ? (text == "True" ? "true" : "false")
                                                             : text);
      params_[key] = v;
    };
    params().declareParam<std::string>(key, set, get);
  }
  params().declareParam<bool>(
      "anytime", [this](bool v) { anytime_ = v; }, [this] { return anytime_; });
  params().declareParam<double>(
      "time_limit_cap", [this](double v) { time_limit_cap_ = v; },
      [this] { return time_limit_cap_; });
}

ob::PlannerStatus MpcMpnetPlanner::solve(const ob::PlannerTerminationCondition& ptc) {
  checkValidity();
  const int n = visit_system(world_.system, [](auto s) { return decltype(s)::kStateDim; });
  const ob::State* start = pdef_->getStartState(0);
  const auto* goal = pdef_->getGoal()->as<ob::GoalSampleableRegion>();
  if (!start || !goal || goal->maxSampleCount() < 1) {
    OMPL_ERROR("%s: needs a start state and a goal that can be sampled", getName().c_str());
    return ob::PlannerStatus::INVALID_GOAL;
  }
  ob::State* g = si_->allocState();
  goal->sampleGoal(g);
  PlanQuery q;
  q.world = &world_;
  q.start = read_state(start, n);
  q.goal = read_state(g, n);
  si_->freeState(g);
  q.termination.time_limit_s = time_limit_cap_;
  q.termination.stop_requested = [&ptc] { return ptc(); };
  q.termination.stop_at_first_solution = !anytime_;
  q.seed = seed_++;
  q.model = model_;
  q.params = params_;
  PlanResult r;
  try {
    r = run_planner(planner_, q);
  } catch (const Error& e) {
    OMPL_ERROR("%s: %s", getName().c_str(), e.what());
    return ob::PlannerStatus::CRASH;
  }
  if (!r.solved) return ob::PlannerStatus::TIMEOUT;

  auto path = std::make_shared<oc::PathControl>(si_);
  auto* csi = static_cast<oc::SpaceInformation*>(si_.get());
  const double dt = csi->getPropagationStepSize();
  double steps = 0;
  ob::State* s = si_->allocState();
  write_state(s, q.start, 0);
  path->append(s);
  last_states_ = {q.start};
  for (const PlanSegment& seg : r.segments) {
    oc::Control* c = csi->allocControl();
    double* cv = c->as<oc::RealVectorControlSpace::ControlType>()->values;
    for (std::size_t i = 0; i < seg.control.size(); ++i) cv[i] = seg.control[i];
    steps += std::round(seg.duration / dt);
    write_state(s, seg.state, steps);
    path->append(s, c, seg.duration);
    csi->freeControl(c);
    last_states_.push_back(seg.state);
  }
  si_->freeState(s);
  pdef_->addSolutionPath(path, false, 0.0, getName());
  return ob::PlannerStatus::EXACT_SOLUTION;
}

void MpcMpnetPlanner::clear() {
  ob::Planner::clear();
  last_states_.clear();
  free_data_states();
}

MpcMpnetPlanner::~MpcMpnetPlanner() {
  free_data_states();
}

void MpcMpnetPlanner::free_data_states() const {
  for (ob::State* s : data_states_) si_->freeState(s);
  data_states_.clear();
}

void MpcMpnetPlanner::getPlannerData(ob::PlannerData& data) const {
  ob::Planner::getPlannerData(data);
  // PlannerData points at states it does not own: they live here until clear().
  unsigned previous = 0;
  for (std::size_t i = 0; i < last_states_.size(); ++i) {
    ob::State* s = si_->allocState();
    write_state(s, last_states_[i], 0);
    data_states_.push_back(s);
    const unsigned index = i == 0 ? data.addStartVertex(ob::PlannerDataVertex(s))
                                  : data.addVertex(ob::PlannerDataVertex(s));
    if (i > 0) data.addEdge(previous, index);
    previous = index;
  }
}

}  // namespace mpcmpnet
