// OMPL baselines: each system wrapped as an ompl::control problem so that OMPL's SST and RRT
// solve exactly our problems.
//
// How each piece matches our own planners:
// - State space: RealVectorStateSpace of dimension n + 1. Components 0..n-1 are the system state
//   (bounds S::kStateLo/Hi); component n is the number of integration steps from the root (an
//   exact integer in a double), which the propagator advances and which gives the time-to-reach
//   cost. distance() is exactly S::distance on the first n components (whatever the
//   system's metric: a tip distance, a compound metric, wrapped angles), so OMPL's nearest neighbours,
//   SST's selection (δ_near) and pruning (δ_drain) radii and the goal all use our metric.
//   Uniform samples come from S::sample_state through a custom StateSampler.
// - Propagation: the propagation step size is S::kDt and the StatePropagator performs exactly
//   one step (clip the control, euler_step<S>, i.e. Euler + enforce_bounds) per call.
//   OMPL's SST and RRT (through SimpleDirectedControlSampler) extend the tree with
//   SpaceInformation::propagateWhileValid, which calls the propagator once per step and the
//   StateValidityChecker (is_valid<S>) on every resulting state, stopping at the first invalid
//   one — the same per-step semantics as mpcmpnet::propagate<S>. SST keeps a motion only when all
//   sampled steps are valid; RRT keeps the valid prefix when it has at least min_steps.
// - Controls: uniform in [S::kControlLo, S::kControlHi]; durations uniform integers in
//   [min_steps, max_steps].
// - Goal: distance S::distance(x, goal) ≤ S::kGoalRadius; goal biasing samples the goal state.
// - Cost: an OptimizationObjective whose motion cost is the step-count difference of the two
//   states, so a path's cost is its number of steps (exact integer arithmetic); reported in
//   seconds (sum of segment durations). The objective's isSatisfied implements stopping: always
//   at the first solution (the DEPENDENCIES.md pitfall: a cost threshold of +inf), else once the
//   cost ≤ cost_bound, else never (anytime until the time / iteration limit).
// - The result's segments are rebuilt by replaying the solution's controls with propagate<S>
//   from the start, so recorded end states are our own and the plan passes `mpcmpnet verify`.
#include "mpcmpnet/ompl/ompl_planners.hpp"

#include <ompl/base/OptimizationObjective.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/StateSampler.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/goals/GoalSampleableRegion.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/control/ControlSampler.h>
#include <ompl/control/PathControl.h>
#include <ompl/control/SimpleSetup.h>
#include <ompl/control/SpaceInformation.h>
#include <ompl/control/StatePropagator.h>
#include <ompl/control/planners/rrt/RRT.h>
#include <ompl/control/planners/sst/SST.h>
#include <ompl/control/spaces/RealVectorControlSpace.h>
#include <ompl/util/Console.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>

#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/core/rng.hpp"
#include "mpcmpnet/propagate/propagate.hpp"
#include "mpcmpnet/systems/registry.hpp"

namespace mpcmpnet {

namespace ob = ompl::base;
namespace oc = ompl::control;

namespace {

using Clock = std::chrono::steady_clock;

// Stream ids for derive_seed(seed, {id}).
enum : std::uint64_t { kStreamStates = 1, kStreamControls = 2, kStreamPlanner = 3 };

std::uint_fast32_t ompl_seed(std::uint64_t seed, std::uint64_t stream) {
  return static_cast<std::uint_fast32_t>(derive_seed(seed, {stream}) & 0xffffffffull);
}

// Shared bookkeeping of one query: clock, iteration counter, solution history.
struct Context {
  Clock::time_point t0;
  double dt = 0;
  std::int64_t iterations = 0;
  double best_steps = std::numeric_limits<double>::infinity();
  std::vector<CostSample> history;

  double elapsed() const { return std::chrono::duration<double>(Clock::now() - t0).count(); }
};

template <System S>
typename S::State to_state(const ob::State* s) {
  const double* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
  typename S::State x;
  for (int i = 0; i < S::kStateDim; ++i) x[i] = v[i];
  return x;
}

template <System S>
void write_state(ob::State* s, const typename S::State& x, double steps) {
  double* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
  for (int i = 0; i < S::kStateDim; ++i) v[i] = x[i];
  v[S::kStateDim] = steps;
}

template <System S>
double steps_of(const ob::State* s) {
  return s->as<ob::RealVectorStateSpace::StateType>()->values[S::kStateDim];
}

// Uniform samples through S::sample_state (our Rng, seeded per query).
template <System S>
class SystemStateSampler : public ob::StateSampler {
 public:
  SystemStateSampler(const ob::StateSpace* space, std::uint64_t seed)
      : ob::StateSampler(space), own_rng_(seed) {}
  void sampleUniform(ob::State* s) override { write_state<S>(s, S::sample_state(own_rng_), 0.0); }
  // Not used by the control planners; kept well-defined.
  void sampleUniformNear(ob::State* s, const ob::State* near, double distance) override {
    typename S::State x = to_state<S>(near);
    for (int i = 0; i < S::kStateDim; ++i) x[i] += own_rng_.uniform(-distance, distance);
    S::project(x);
    write_state<S>(s, x, 0.0);
  }
  void sampleGaussian(ob::State* s, const ob::State* mean, double stddev) override {
    typename S::State x = to_state<S>(mean);
    for (int i = 0; i < S::kStateDim; ++i) x[i] += own_rng_.normal(0.0, stddev);
    S::project(x);
    write_state<S>(s, x, 0.0);
  }

 private:
  Rng own_rng_;
};

template <System S>
class SystemStateSpace : public ob::RealVectorStateSpace {
 public:
  SystemStateSpace() : ob::RealVectorStateSpace(S::kStateDim + 1) {
    setName(std::string("mpcmpnet_") + S::kName);
    ob::RealVectorBounds b(S::kStateDim + 1);
    for (int i = 0; i < S::kStateDim; ++i) {
      b.setLow(i, S::kStateLo[i]);
      b.setHigh(i, S::kStateHi[i]);
    }
    b.setLow(S::kStateDim, 0.0);
    b.setHigh(S::kStateDim, 1e15);
    setBounds(b);
  }
  double distance(const ob::State* a, const ob::State* b) const override {
    return S::distance(to_state<S>(a), to_state<S>(b));
  }
  bool satisfiesBounds(const ob::State* s) const override {
    return S::in_bounds(to_state<S>(s)) && steps_of<S>(s) >= 0.0;
  }
  void enforceBounds(ob::State* s) const override {
    typename S::State x = to_state<S>(s);
    S::project(x);
    write_state<S>(s, x, std::max(0.0, steps_of<S>(s)));
  }
  // Extent of the system state only (the step counter has no extent).
  double getMaximumExtent() const override {
    double e = 0;
    for (int i = 0; i < S::kStateDim; ++i) e += std::pow(S::kStateHi[i] - S::kStateLo[i], 2);
    return std::sqrt(e);
  }
  bool isMetricSpace() const override { return true; }
  ob::StateSamplerPtr allocDefaultStateSampler() const override {
    return std::make_shared<SystemStateSampler<S>>(this, sampler_seed_ + sampler_count_++);
  }
  void set_sampler_seed(std::uint64_t seed) { sampler_seed_ = seed; }

 private:
  std::uint64_t sampler_seed_ = 0;
  mutable std::uint64_t sampler_count_ = 0;
};

template <System S>
class SystemValidityChecker : public ob::StateValidityChecker {
 public:
  SystemValidityChecker(const ob::SpaceInformationPtr& si, const World& world)
      : ob::StateValidityChecker(si), world_(world) {}
  // Keeps the world alive (a SimpleSetup made for OMPL users outlives the caller's world).
  SystemValidityChecker(const ob::SpaceInformationPtr& si, std::shared_ptr<const World> world)
      : ob::StateValidityChecker(si), owned_(std::move(world)), world_(*owned_) {}
  bool isValid(const ob::State* s) const override { return is_valid<S>(to_state<S>(s), world_); }

 private:
  std::shared_ptr<const World> owned_;
  const World& world_;
};

// One call = `duration` / S::kDt Euler steps (exactly one: the propagation step size is S::kDt,
// so propagateWhileValid checks validity after every step).
template <System S>
class SystemPropagator : public oc::StatePropagator {
 public:
  explicit SystemPropagator(const oc::SpaceInformationPtr& si) : oc::StatePropagator(si) {}
  void propagate(const ob::State* from, const oc::Control* control, double duration,
                 ob::State* result) const override {
    typename S::State x = to_state<S>(from);
    const double steps0 = steps_of<S>(from);
    const double* cv = control->as<oc::RealVectorControlSpace::ControlType>()->values;
    typename S::Control u;
    for (int i = 0; i < S::kControlDim; ++i) u[i] = cv[i];
    clip_control<S>(u);
    const long long n = std::llround(duration / S::kDt);
    for (long long k = 0; k < n; ++k) euler_step<S>(x, u, S::kDt);
    write_state<S>(result, x, steps0 + static_cast<double>(n));
  }
  bool canPropagateBackward() const override { return false; }
};

// Uniform controls and durations from our Rng (same distribution as sample_control<S>).
template <System S>
class SystemControlSampler : public oc::ControlSampler {
 public:
  SystemControlSampler(const oc::ControlSpace* space, std::uint64_t seed)
      : oc::ControlSampler(space), own_rng_(seed) {}
  void sample(oc::Control* control) override {
    double* v = control->as<oc::RealVectorControlSpace::ControlType>()->values;
    const typename S::Control u = sample_control<S>(own_rng_);
    for (int i = 0; i < S::kControlDim; ++i) v[i] = u[i];
  }
  unsigned int sampleStepCount(unsigned int min_steps, unsigned int max_steps) override {
    return static_cast<unsigned int>(own_rng_.uniform_int(min_steps, max_steps));
  }

 private:
  Rng own_rng_;
};

// Goal region in our metric. isSatisfied also records every improvement of the best solution:
// SST accepts a goal state as a new solution exactly when its cost (= its step count) beats the
// previous one, and RRT stops at the first, so this mirrors the planners' own solution updates.
template <System S>
class SystemGoal : public ob::GoalSampleableRegion {
 public:
  SystemGoal(const ob::SpaceInformationPtr& si, const typename S::State& goal, Context& ctx)
      : ob::GoalSampleableRegion(si), goal_(goal), ctx_(ctx) {
    setThreshold(S::kGoalRadius);
  }
  SystemGoal(const ob::SpaceInformationPtr& si, const typename S::State& goal,
             std::shared_ptr<Context> ctx)
      : ob::GoalSampleableRegion(si), goal_(goal), owned_(std::move(ctx)), ctx_(*owned_) {
    setThreshold(S::kGoalRadius);
  }
  double distanceGoal(const ob::State* s) const override {
    return S::distance(to_state<S>(s), goal_);
  }
  bool isSatisfied(const ob::State* s, double* distance) const override {
    const double d = distanceGoal(s);
    if (distance) *distance = d;
    const bool ok = d <= threshold_;
    if (ok) {
      const double steps = steps_of<S>(s);
      if (steps < ctx_.best_steps) {
        ctx_.best_steps = steps;
        ctx_.history.push_back({ctx_.elapsed(), steps * ctx_.dt, ctx_.iterations});
      }
    }
    return ok;
  }
  bool isSatisfied(const ob::State* s) const override { return isSatisfied(s, nullptr); }
  void sampleGoal(ob::State* s) const override { write_state<S>(s, goal_, 0.0); }
  unsigned int maxSampleCount() const override { return 1; }

 private:
  typename S::State goal_;
  std::shared_ptr<Context> owned_;
  Context& ctx_;
};

// Cost = number of integration steps (time-to-reach / S::kDt), exact.
class StepCountObjective : public ob::OptimizationObjective {
 public:
  // satisfied_steps: a cost ≤ this stops the planner (+inf: the first solution; -1: never).
  StepCountObjective(const ob::SpaceInformationPtr& si, int state_dim, double satisfied_steps)
      : ob::OptimizationObjective(si), n_(state_dim), satisfied_steps_(satisfied_steps) {
    description_ = "time to reach (integration steps)";
    setCostThreshold(ob::Cost(satisfied_steps));
  }
  ob::Cost stateCost(const ob::State*) const override { return identityCost(); }
  ob::Cost motionCost(const ob::State* a, const ob::State* b) const override {
    const double* va = a->as<ob::RealVectorStateSpace::StateType>()->values;
    const double* vb = b->as<ob::RealVectorStateSpace::StateType>()->values;
    return ob::Cost(vb[n_] - va[n_]);
  }
  bool isSatisfied(ob::Cost c) const override {
    return std::isfinite(c.value()) && c.value() <= satisfied_steps_;
  }

 private:
  int n_;
  double satisfied_steps_;
};

// Planners with their random streams seeded per query and their tree size exposed.
class SeededSST : public oc::SST {
 public:
  SeededSST(const oc::SpaceInformationPtr& si, std::uint_fast32_t seed) : oc::SST(si) {
    rng_.setLocalSeed(seed);
  }
  std::int64_t tree_size() const { return nn_ ? static_cast<std::int64_t>(nn_->size()) : 0; }
};

class SeededRRT : public oc::RRT {
 public:
  SeededRRT(const oc::SpaceInformationPtr& si, std::uint_fast32_t seed) : oc::RRT(si) {
    rng_.setLocalSeed(seed);
  }
  std::int64_t tree_size() const { return nn_ ? static_cast<std::int64_t>(nn_->size()) : 0; }
};

// The system's state space and control space, their samplers seeded from `seed` (one stream
// each), as ompl-sst and make_simple_setup plan in them.
template <System S>
std::shared_ptr<oc::RealVectorControlSpace> make_control_space(std::uint64_t seed) {
  auto space = std::make_shared<SystemStateSpace<S>>();
  space->set_sampler_seed(derive_seed(seed, {kStreamStates}));
  auto cspace = std::make_shared<oc::RealVectorControlSpace>(space, S::kControlDim);
  ob::RealVectorBounds cb(S::kControlDim);
  for (int i = 0; i < S::kControlDim; ++i) {
    cb.setLow(i, S::kControlLo[i]);
    cb.setHigh(i, S::kControlHi[i]);
  }
  cspace->setBounds(cb);
  const std::uint64_t control_seed = derive_seed(seed, {kStreamControls});
  auto control_count = std::make_shared<std::uint64_t>(0);
  cspace->setControlSamplerAllocator([control_seed, control_count](const oc::ControlSpace* cs) {
    return std::make_shared<SystemControlSampler<S>>(cs, control_seed + (*control_count)++);
  });
  return cspace;
}

template <System S>
typename S::State state_from_vector(const std::vector<double>& v, const char* what) {
  if (static_cast<int>(v.size()) != S::kStateDim)
    fail("solve_ompl", std::string(what) + " has " + std::to_string(v.size()) +
                           " components; system '" + S::kName + "' needs " +
                           std::to_string(S::kStateDim));
  typename S::State x;
  for (int i = 0; i < S::kStateDim; ++i) {
    if (!std::isfinite(v[i])) fail("solve_ompl", std::string(what) + " is not finite");
    x[i] = v[i];
  }
  return x;
}

int pick(int v, int dflt) {
  return v >= 0 ? v : dflt;
}
double pick(double v, double dflt) {
  return v >= 0 ? v : dflt;
}

template <System S>
PlanResult solve_for(bool use_sst, const World& world, const std::vector<double>& start_v,
                     const std::vector<double>& goal_v, const Termination& term, std::uint64_t seed,
                     const OmplSettings& settings, Clock::time_point t0) {
  using State = typename S::State;
  const State start = state_from_vector<S>(start_v, "start");
  const State goal = state_from_vector<S>(goal_v, "goal");
  const int min_steps = pick(settings.min_steps, S::kSstMinSteps);
  const int max_steps = pick(settings.max_steps, S::kSstMaxSteps);
  if (min_steps < 1 || max_steps < min_steps)
    fail("solve_ompl", "control steps must satisfy 1 <= min <= max (got " +
                           std::to_string(min_steps) + ", " + std::to_string(max_steps) + ")");
  const double delta_near = pick(settings.delta_near, S::kSstDeltaNear);
  const double delta_drain = pick(settings.delta_drain, S::kSstDeltaDrain);
  if (!(settings.goal_bias >= 0.0 && settings.goal_bias <= 1.0))
    fail("solve_ompl", "goal bias must be in [0, 1]");

  Context ctx;
  ctx.t0 = t0;
  ctx.dt = S::kDt;
  PlanResult result;

  auto finish = [&](PlanResult& r) -> PlanResult& {
    r.time_s = ctx.elapsed();
    r.iterations = ctx.iterations;
    return r;
  };
  if (!is_valid<S>(start, world)) return finish(result);  // nothing to plan from

  auto cspace = make_control_space<S>(seed);
  auto space = cspace->getStateSpace();

  auto si = std::make_shared<oc::SpaceInformation>(space, cspace);
  si->setStateValidityChecker(std::make_shared<SystemValidityChecker<S>>(si, world));
  si->setStatePropagator(std::make_shared<SystemPropagator<S>>(si));
  si->setPropagationStepSize(S::kDt);
  si->setMinMaxControlDuration(static_cast<unsigned>(min_steps), static_cast<unsigned>(max_steps));
  si->setup();

  // Problem.
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  {
    ob::State* s = si->allocState();
    write_state<S>(s, start, 0.0);
    pdef->addStartState(s);
    si->freeState(s);
  }
  pdef->setGoal(std::make_shared<SystemGoal<S>>(si, goal, ctx));
  double satisfied_steps = -1.0;  // never: anytime until the limits
  if (term.stop_at_first_solution)
    satisfied_steps = std::numeric_limits<double>::infinity();
  else if (term.cost_bound > 0)
    satisfied_steps = std::floor(term.cost_bound / S::kDt + 1e-9);
  pdef->setOptimizationObjective(
      std::make_shared<StepCountObjective>(si, S::kStateDim, satisfied_steps));

  // Planner.
  const std::uint_fast32_t planner_seed = ompl_seed(seed, kStreamPlanner);
  std::shared_ptr<ob::Planner> planner;
  std::function<std::int64_t()> tree_size;
  if (use_sst) {
    auto sst = std::make_shared<SeededSST>(si, planner_seed);
    sst->setGoalBias(settings.goal_bias);
    sst->setSelectionRadius(delta_near);
    sst->setPruningRadius(delta_drain);
    tree_size = [p = sst.get()] { return p->tree_size(); };
    planner = sst;
  } else {
    auto rrt = std::make_shared<SeededRRT>(si, planner_seed);
    rrt->setGoalBias(settings.goal_bias);
    rrt->setIntermediateStates(false);
    tree_size = [p = rrt.get()] { return p->tree_size(); };
    planner = rrt;
  }
  planner->setProblemDefinition(pdef);
  planner->setup();

  // Termination: evaluated by SST and RRT once at the top of every iteration of their main loop,
  // so the number of evaluations that say "go on" is the number of iterations.
  const double time_limit =
      term.time_limit_s > 0 ? term.time_limit_s : std::numeric_limits<double>::infinity();
  const std::int64_t max_iterations = term.max_iterations;
  ob::PlannerTerminationCondition ptc([&ctx, time_limit, max_iterations] {
    if (max_iterations > 0 && ctx.iterations >= max_iterations) return true;
    if (ctx.elapsed() >= time_limit) return true;
    ++ctx.iterations;
    return false;
  });
  const ob::PlannerStatus status = planner->solve(ptc);
  result.tree_size = tree_size();

  if (status == ob::PlannerStatus::EXACT_SOLUTION && pdef->hasExactSolution()) {
    const ob::PathPtr solution = pdef->getSolutionPath();
    const oc::PathControl* path = solution->as<oc::PathControl>();
    State x = start;
    bool ok = true;
    double cost = 0;
    for (std::size_t i = 0; i < path->getControlCount() && ok; ++i) {
      const oc::Control* control = path->getControl(i);
      const double* cv = control->as<oc::RealVectorControlSpace::ControlType>()->values;
      typename S::Control u;
      for (int k = 0; k < S::kControlDim; ++k) u[k] = cv[k];
      const long long steps = std::llround(path->getControlDuration(i) / S::kDt);
      if (propagate<S>(x, u, static_cast<int>(steps), world) != steps) ok = false;
      PlanSegment seg;
      seg.control.assign(u.begin(), u.end());
      seg.duration = static_cast<double>(steps) * S::kDt;
      seg.state.assign(x.begin(), x.end());
      cost += seg.duration;
      result.segments.push_back(std::move(seg));
    }
    // The replay is bit-identical to OMPL's propagation; these checks are a safety net.
    if (ok && !result.segments.empty() && S::distance(x, goal) <= S::kGoalRadius) {
      result.solved = true;
      result.cost = cost;
    } else {
      result.segments.clear();
    }
  }
  // The history's last entry is the returned solution (SST and RRT return their best).
  if (result.solved) result.cost_history = std::move(ctx.history);
  if (!result.cost_history.empty())
    result.first_solution_time_s = result.cost_history.front().time_s;
  if (term.record_cost_threshold > 0)
    for (const CostSample& c : result.cost_history)
      if (c.cost <= term.record_cost_threshold + 1e-9) {
        result.threshold_time_s = c.time_s;
        break;
      }
  return finish(result);
}

template <System S>
oc::SimpleSetupPtr simple_setup_for(const World& world, const std::vector<double>& start_v,
                                    const std::vector<double>& goal_v, std::uint64_t seed) {
  const auto start = state_from_vector<S>(start_v, "start");
  const auto goal = state_from_vector<S>(goal_v, "goal");
  auto cspace = make_control_space<S>(seed);
  auto ss = std::make_shared<oc::SimpleSetup>(cspace);
  const oc::SpaceInformationPtr& si = ss->getSpaceInformation();
  si->setStateValidityChecker(
      std::make_shared<SystemValidityChecker<S>>(si, std::make_shared<const World>(world)));
  si->setStatePropagator(std::make_shared<SystemPropagator<S>>(si));
  si->setPropagationStepSize(S::kDt);
  si->setMinMaxControlDuration(static_cast<unsigned>(S::kSstMinSteps),
                               static_cast<unsigned>(S::kSstMaxSteps));
  ob::ScopedState<> s(cspace->getStateSpace());
  write_state<S>(s.get(), start, 0.0);
  ss->setStartState(s);
  auto ctx = std::make_shared<Context>();
  ctx->t0 = Clock::now();
  ctx->dt = S::kDt;
  ss->setGoal(std::make_shared<SystemGoal<S>>(si, goal, ctx));
  ss->setOptimizationObjective(std::make_shared<StepCountObjective>(
      si, S::kStateDim, std::numeric_limits<double>::infinity()));
  return ss;
}

}  // namespace

oc::SimpleSetupPtr make_simple_setup(const World& world, const std::vector<double>& start,
                                     const std::vector<double>& goal, std::uint64_t seed) {
  return visit_system(world.system, [&](auto s) {
    return simple_setup_for<decltype(s)>(world, start, goal, seed);
  });
}

bool is_ompl_planner(const std::string& planner) {
  for (const char* n : kOmplPlannerNames)
    if (planner == n) return true;
  return false;
}

PlanResult solve_ompl(const std::string& planner, const World& world,
                      const std::vector<double>& start, const std::vector<double>& goal,
                      const Termination& term, std::uint64_t seed, const OmplSettings& settings) {
  const Clock::time_point t0 = Clock::now();
  if (!is_ompl_planner(planner))
    fail("", "unknown OMPL planner '" + planner + "' (expected one of: ompl-sst, ompl-rrt)");
  // OMPL's console output off (once: the level is a process-wide setting).
  static std::once_flag quiet;
  std::call_once(quiet, [] { ompl::msg::setLogLevel(ompl::msg::LOG_NONE); });
  const bool use_sst = planner == "ompl-sst";
  return visit_system(world.system, [&](auto s) {
    return solve_for<decltype(s)>(use_sst, world, start, goal, term, seed, settings, t0);
  });
}

}  // namespace mpcmpnet
