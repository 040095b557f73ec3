#include "mpcmpnet/plan/verify.hpp"

#include <cmath>

#include "mpcmpnet/propagate/propagate.hpp"
#include "mpcmpnet/systems/registry.hpp"

namespace mpcmpnet {

namespace {

template <System S>
std::string describe_invalid(const typename S::State& x, const World& w) {
  if (!S::in_bounds(x)) return "out of bounds at " + format_vector(x.data(), S::kStateDim);
  if (S::collides(x, w)) return "in collision at " + format_vector(x.data(), S::kStateDim);
  return "valid";
}

template <System S>
VerifyResult verify_for(const Plan& p) {
  using State = typename S::State;
  using Control = typename S::Control;
  VerifyResult r;
  const World& w = *p.world;
  State x;
  for (int i = 0; i < S::kStateDim; ++i) x[i] = p.start[i];
  State goal;
  for (int i = 0; i < S::kStateDim; ++i) goal[i] = p.goal[i];
  // The system's own step and goal region decide, whatever the plan states.
  constexpr double dt = S::kDt;
  constexpr double goal_radius = S::kGoalRadius;
  if (!is_valid<S>(x, w)) {
    r.message = "start is " + describe_invalid<S>(x, w);
    return r;
  }
  if (!p.solved) {
    r.message = "plan reports no solution";
    return r;
  }
  double cost = 0;
  for (std::size_t k = 0; k < p.segments.size(); ++k) {
    const PlanSegment& seg = p.segments[k];
    const std::string at = "segment " + std::to_string(k) + ": ";
    Control u;
    for (int i = 0; i < S::kControlDim; ++i) {
      u[i] = seg.control[i];
      if (u[i] < S::kControlLo[i] - 1e-12 || u[i] > S::kControlHi[i] + 1e-12) {
        r.message = at + "control[" + std::to_string(i) + "] = " + std::to_string(u[i]) +
                    " is outside its bounds";
        return r;
      }
    }
    const double exact = seg.duration / dt;
    const long long steps = std::llround(exact);
    if (std::fabs(exact - static_cast<double>(steps)) > 1e-6) {
      r.message = at + "duration " + std::to_string(seg.duration) +
                  " is not a whole number of integration steps of " + std::to_string(dt);
      return r;
    }
    if (steps > kMaxPlanSegmentSteps) {
      r.message = at + std::to_string(steps) + " integration steps is more than " +
                  std::to_string(kMaxPlanSegmentSteps);
      return r;
    }
    const int done = propagate<S>(x, u, static_cast<int>(steps), w, dt);
    if (done < steps) {
      State bad = x;
      euler_step<S>(bad, u, dt);
      r.message = at + "step " + std::to_string(done + 1) + " of " + std::to_string(steps) +
                  " is " + describe_invalid<S>(bad, w);
      return r;
    }
    State recorded;
    for (int i = 0; i < S::kStateDim; ++i) recorded[i] = seg.state[i];
    const double diff = max_component_difference<S>(recorded, x);
    if (!(diff <= kVerifyStateTolerance)) {
      r.message = at + "recorded end state differs from the replay by " + std::to_string(diff) +
                  " (tolerance " + std::to_string(kVerifyStateTolerance) + "); replay gives " +
                  format_vector(x.data(), S::kStateDim);
      return r;
    }
    cost += static_cast<double>(steps) * dt;
  }
  r.replay_cost = cost;
  r.final_distance = S::distance(x, goal);
  if (!(r.final_distance <= goal_radius + 1e-9)) {
    r.message = "end state is " + std::to_string(r.final_distance) + " from the goal (radius " +
                std::to_string(goal_radius) + ")";
    return r;
  }
  if (std::fabs(cost - p.cost) > 1e-6 * std::max(1.0, cost)) {
    r.message = "recorded cost " + std::to_string(p.cost) + " differs from the replayed " +
                std::to_string(cost);
    return r;
  }
  r.valid = true;
  r.message = "ok: " + std::to_string(p.segments.size()) + " segments, cost " +
              std::to_string(cost) + " s, end " + std::to_string(r.final_distance) +
              " from the goal (radius " + std::to_string(goal_radius) + ")";
  return r;
}

}  // namespace

VerifyResult verify_plan(const Plan& p) {
  return visit_system(p.system, [&](auto s) { return verify_for<decltype(s)>(p); });
}

}  // namespace mpcmpnet
