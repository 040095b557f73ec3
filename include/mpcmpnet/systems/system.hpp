#pragma once
// What every system provides, and the generic operations built on it. Algorithms are templates
// over a System; the registry (registry.hpp) instantiates them once per system.
#include <array>
#include <concepts>
#include <span>
#include <string>
#include <vector>

#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/core/io.hpp"
#include "mpcmpnet/core/math.hpp"
#include "mpcmpnet/core/rng.hpp"
#include "mpcmpnet/core/simd.hpp"
#include "mpcmpnet/systems/benchmark.hpp"
#include "mpcmpnet/systems/drawing.hpp"
#include "mpcmpnet/world/rules.hpp"
#include "mpcmpnet/world/world.hpp"

namespace mpcmpnet {

template <class S>
concept System = requires(typename S::State x, typename S::Control u, const World& w, Rng& r,
                          std::array<int, 2> dims, std::array<typename S::State, 2>& two) {
  { S::kName } -> std::convertible_to<const char*>;
  { S::kStateDim } -> std::convertible_to<int>;
  { S::kControlDim } -> std::convertible_to<int>;
  { S::kDt } -> std::convertible_to<double>;
  { S::kGoalRadius } -> std::convertible_to<double>;
  S::derivative(x, u, x);
  S::enforce_bounds(x);
  S::project(x);
  { S::in_bounds(x) } -> std::same_as<bool>;
  { S::collides(x, w) } -> std::same_as<bool>;
  { S::distance(x, x) } -> std::same_as<double>;
  { S::sample_state(r) } -> std::same_as<typename S::State>;
  // Its worlds, problems and expert (docs/SYSTEMS.md): the rules live in the system's file.
  { S::kObstacleWidth } -> std::convertible_to<double>;
  { S::kStandardWorldsFromOriginalStudy } -> std::convertible_to<bool>;
  { S::sample_obstacles(r) } -> std::same_as<std::vector<ObstacleCenter>>;
  { S::sample_problem(r, x, x) } -> std::same_as<bool>;
  { S::kExpertIterations } -> std::convertible_to<std::int64_t>;
  { S::kMinStartGoalSeparation } -> std::convertible_to<double>;
  // Its networks (docs/NETWORKS.md): the default architecture and the pairs' intervals.
  { S::kNetworkArchitecture } -> std::convertible_to<const char*>;
  { S::kGeneratorPairInterval } -> std::convertible_to<double>;
  { S::kDiscriminatorPairInterval } -> std::convertible_to<double>;
  { S::rest_state() } -> std::same_as<typename S::State>;
  // Its name in tables and pictures, and its benchmark.
  { S::kLabel } -> std::convertible_to<const char*>;
  { S::kBenchmark } -> std::convertible_to<BenchmarkProtocol>;
  // How it is drawn (drawing.hpp): the point its path goes through, the states drawn at a
  // point of a workspace panel (nearest to a given one), the robot at a pose, the scenery.
  { S::kDrawing } -> std::convertible_to<drawing::Style>;
  { S::path_point(x) } -> std::same_as<drawing::Point>;
  { S::states_at_path_point(x, 0.0, 0.0, dims, two) } -> std::same_as<int>;
  { S::pose_marks(x) } -> std::same_as<std::vector<drawing::PoseMark>>;
  { S::scenery() } -> std::same_as<std::vector<drawing::SceneryMark>>;
};

// Optional: `kDistanceBoundDims = k` says S::distance(a, b) is at least the Euclidean distance
// of the first k components, so a steer's loss test can reject a state from them alone.
template <class S>
inline constexpr int kDistanceBoundDims = [] {
  if constexpr (requires { S::kDistanceBoundDims; })
    return static_cast<int>(S::kDistanceBoundDims);
  else
    return 0;
}();

// Optional: `kRolloutLockStep = true` asks the CEM rollouts without a pool to advance all
// samples one step at a time (steer/kernels.hpp, rollout_lockstep) instead of sample by sample.
template <class S>
inline constexpr bool kRolloutLockStep = [] {
  if constexpr (requires { S::kRolloutLockStep; })
    return static_cast<bool>(S::kRolloutLockStep);
  else
    return false;
}();

// Valid = inside the state bounds and collision-free.
template <System S>
inline bool is_valid(const typename S::State& x, const World& w) {
  return S::in_bounds(x) && !S::collides(x, w);
}

// Whether x is in the goal region: S::distance(x, goal) ≤ S::kGoalRadius. A system with
// distance_within(a, b, bound) (the same value when ≤ bound) answers it without the terms it
// need not compute.
template <System S>
inline bool in_goal_region(const typename S::State& x, const typename S::State& goal) {
  if constexpr (requires { S::distance_within(x, goal, S::kGoalRadius); })
    return S::distance_within(x, goal, S::kGoalRadius) <= S::kGoalRadius;
  else
    return S::distance(x, goal) <= S::kGoalRadius;
}

// Optional: the per-state values that a system's dynamics and its collision check share (the
// sines and cosines of its angles), as `StepCache step_cache(x)` with
// `derivative(x, cache, u, dx)` and `collides(x, cache, w)`. Propagation then computes them once
// per integration step instead of twice. The uncached derivative() and collides() must be the
// cached ones applied to step_cache(x), so both paths give bit-identical results.
template <class S>
concept HasStepCache = requires(const typename S::State& x, const typename S::Control& u,
                                typename S::State& dx, const World& w) {
  typename S::StepCache;
  { S::step_cache(x) } -> std::same_as<typename S::StepCache>;
  S::derivative(x, S::step_cache(x), u, dx);
  { S::collides(x, S::step_cache(x), w) } -> std::same_as<bool>;
};

struct NoStepCache {};

template <class S>
struct StepCacheOf {
  using type = NoStepCache;
};
template <HasStepCache S>
struct StepCacheOf<S> {
  using type = typename S::StepCache;
};
template <class S>
using StepCache = typename StepCacheOf<S>::type;

template <System S>
inline StepCache<S> step_cache(const typename S::State& x) {
  if constexpr (HasStepCache<S>)
    return S::step_cache(x);
  else
    return {};
}

// Optional: a lane step advancing four states at once (x[d] = component d of each),
// bit-identical per lane to euler_step_valid<S> when `boxes` holds every obstacle that
// `box_reachable(x0, steps, dt, box)` keeps for the rollout from x0, in one of two forms:
// `simd::mask4 step_valid_lanes(x, u, dt, boxes, next)`, or, for a system with a per-lane cache
// of what the step computes from the state (the lane form of HasStepCache), `kLaneCacheDim`
// vectors filled by `lane_cache(x, cache)` and `step_valid_lanes(x, cache, u, dt, boxes, next,
// cache_next)`, which also fills the cache of `next`. The cache is a function of the state
// alone, so recomputing it gives the same bits. Systems whose dynamics call libm sin/cos cannot
// offer a lane step (no four-lane libm matches it bit for bit); those that take sin/cos from
// sincos_poly (core/trig.hpp) can. The CEM rollouts then run
// four samples per register against the obstacles within reach.
template <class S>
concept HasLaneStepCache = requires(const simd::f64x4* x, simd::f64x4* next, double dt,
                                    std::span<const Box> boxes) {
  { S::kLaneCacheDim } -> std::convertible_to<int>;
  S::lane_cache(x, next);
  { S::step_valid_lanes(x, x, x, dt, boxes, next, next) } -> std::same_as<simd::mask4>;
};

template <class S>
concept HasLaneStep = (HasLaneStepCache<S> ||
                       requires(const simd::f64x4* x, simd::f64x4* next, double dt,
                                std::span<const Box> boxes) {
                         {
                           S::step_valid_lanes(x, x, dt, boxes, next)
                           } -> std::same_as<simd::mask4>;
                       }) &&
                      requires(const typename S::State& s, double dt, const Box& b) {
  { S::box_reachable(s, 1, dt, b) } -> std::same_as<bool>;
};

// One lane step from x alone, whichever form the system offers (the cache, if any, computed
// here): the lane form of euler_step_valid<S>.
template <HasLaneStep S>
inline simd::mask4 step_valid_lanes(const simd::f64x4* x, const simd::f64x4* u, double dt,
                                    std::span<const Box> boxes, simd::f64x4* next) {
  if constexpr (HasLaneStepCache<S>) {
    simd::f64x4 c[S::kLaneCacheDim], c_next[S::kLaneCacheDim];
    S::lane_cache(x, c);
    return S::step_valid_lanes(x, c, u, dt, boxes, next, c_next);
  } else {
    return S::step_valid_lanes(x, u, dt, boxes, next);
  }
}

// Lane j of a register of states (x[d] holds component d of the four).
template <System S>
inline typename S::State lane_state(const simd::f64x4* x, int j) {
  typename S::State s;
  for (int d = 0; d < S::kStateDim; ++d) s[d] = x[d][j];
  return s;
}

// A lane kernel's step with the lane cache carried along (HasLaneStepCache), whichever form S
// offers: reset() computes the cache of a register of states, step() advances it by one Euler
// step, and advance(m) moves the lanes in m to the new states' cache (those whose step the
// kernel takes). For a system without a cache it holds nothing that matters.
template <HasLaneStep S>
class LaneStepper {
 public:
  void reset(const simd::f64x4* x) {
    if constexpr (kCached) S::lane_cache(x, cache_);
  }
  simd::mask4 step(const simd::f64x4* x, const simd::f64x4* u, std::span<const Box> boxes,
                   simd::f64x4* next) {
    if constexpr (kCached)
      return S::step_valid_lanes(x, cache_, u, S::kDt, boxes, next, cache_next_);
    else
      return S::step_valid_lanes(x, u, S::kDt, boxes, next);
  }
  void advance(simd::mask4 take) {
    if constexpr (kCached)
      for (int k = 0; k < kDim; ++k) cache_[k] = simd::select(take, cache_next_[k], cache_[k]);
  }

 private:
  static constexpr bool kCached = HasLaneStepCache<S>;
  static constexpr int kDim = [] {
    if constexpr (kCached)
      return S::kLaneCacheDim;
    else
      return 1;
  }();
  simd::f64x4 cache_[kDim], cache_next_[kDim];
};

template <System S>
inline void clip_control(typename S::Control& u) {
  for (int i = 0; i < S::kControlDim; ++i) u[i] = clip(u[i], S::kControlLo[i], S::kControlHi[i]);
}

template <System S>
inline typename S::Control sample_control(Rng& r) {
  typename S::Control u;
  for (int i = 0; i < S::kControlDim; ++i) u[i] = r.uniform(S::kControlLo[i], S::kControlHi[i]);
  return u;
}

// Normalised network coordinates (docs/SYSTEMS.md, Network inputs): x / scale, and back (then
// projected).
template <System S, class T>
inline void normalize_state(const typename S::State& x, T* out) {
  for (int i = 0; i < S::kStateDim; ++i) out[i] = static_cast<T>(x[i] / S::kNormScale[i]);
}
template <System S, class T>
inline typename S::State denormalize_state(const T* in) {
  typename S::State x;
  for (int i = 0; i < S::kStateDim; ++i) x[i] = static_cast<double>(in[i]) * S::kNormScale[i];
  S::project(x);
  return x;
}

// Component-wise difference with angles wrapped: a − b.
template <System S>
inline double state_difference(const typename S::State& a, const typename S::State& b, int i) {
  return S::kIsAngle[i] ? wrap_angle(a[i] - b[i]) : a[i] - b[i];
}

template <System S>
inline double max_component_difference(const typename S::State& a, const typename S::State& b) {
  double m = 0;
  for (int i = 0; i < S::kStateDim; ++i) m = std::max(m, std::fabs(state_difference<S>(a, b, i)));
  return m;
}

// JSON <-> fixed-size vectors with dimension and finiteness checks.
template <std::size_t N>
std::array<double, N> array_from_json(const Json& j, const std::string& what,
                                      const std::string& where) {
  std::vector<double> v = require_number_array(j, what, where, N);
  std::array<double, N> a;
  for (std::size_t i = 0; i < N; ++i) a[i] = v[i];
  return a;
}
template <std::size_t N>
Json array_to_json(const std::array<double, N>& a) {
  Json j = Json::array();
  for (double v : a) j.push_back(v);
  return j;
}

std::string format_vector(const double* v, int n);

}  // namespace mpcmpnet
