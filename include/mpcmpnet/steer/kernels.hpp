#pragma once
// The steering kernels under cem_steer and random_shooting (steer/cem.hpp): the loss, the
// per-thread scratch (structure-of-arrays rollout buffers) and the rollouts themselves, scalar
// and in lanes of four.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "mpcmpnet/core/rng.hpp"
#include "mpcmpnet/core/thread_pool.hpp"
#include "mpcmpnet/propagate/propagate.hpp"
#include "mpcmpnet/propagate/propagate_lanes.hpp"
#include "mpcmpnet/steer/edge.hpp"
#include "mpcmpnet/steer/settings.hpp"
#include "mpcmpnet/systems/system.hpp"

namespace mpcmpnet {

// ---- loss -----------------------------------------------------------------------------------

template <System S>
inline double steer_weight(const CemSettings& c, int i) {
  return c.weights.empty() ? 1.0 : c.weights[i];
}

template <System S>
inline double steer_loss(const typename S::State& x, const typename S::State& target,
                         const CemSettings& c) {
  switch (c.loss) {
    case LossKind::WeightedL1: {
      double l = 0;
      for (int i = 0; i < S::kStateDim; ++i)
        l += steer_weight<S>(c, i) * std::fabs(state_difference<S>(x, target, i));
      return l;
    }
    case LossKind::WeightedL2: {
      double l = 0;
      for (int i = 0; i < S::kStateDim; ++i) {
        const double d = state_difference<S>(x, target, i);
        l += steer_weight<S>(c, i) * d * d;
      }
      return std::sqrt(l);
    }
    case LossKind::Metric:
    default:
      return S::distance(x, target);
  }
}

// loss(x) < r, with cheap rejections (run after every integration step).
template <System S>
inline bool steer_loss_below(const typename S::State& x, const typename S::State& target,
                             const CemSettings& c, double r) {
  if (c.loss == LossKind::WeightedL2) {
    double l = 0;
    for (int i = 0; i < S::kStateDim; ++i) {
      const double d = state_difference<S>(x, target, i);
      l += steer_weight<S>(c, i) * d * d;
    }
    return l < r * r;
  }
  if constexpr (kDistanceBoundDims < S >> 0) {
    // The metric is ≥ the distance of the leading components: reject without the rest.
    if (c.loss == LossKind::Metric) {
      double dp = 0;
      for (int i = 0; i < kDistanceBoundDims<S>; ++i) dp += (x[i] - target[i]) * (x[i] - target[i]);
      if (!(dp < r * r)) return false;
    }
  }
  return steer_loss<S>(x, target, c) < r;
}

// ---- scratch ----------------------------------------------------------------------------------

// Per-thread buffers, grown on demand and reused: nothing is allocated inside the rollout loop.
template <System S>
struct SteerScratch {
  static constexpr int D = S::kStateDim, C = S::kControlDim;
  int n = 0, nt = 0;               // current sample count and segments (the SoA stride is n)
  std::vector<double> x;           // [D][n] current state of every sample
  std::vector<double> u;           // [nt][C][n] control of segment s of sample i
  std::vector<double> t;           // [nt][n] sampled (clipped) duration
  std::vector<int> steps;          // [nt][n] floor(t/dt)
  std::vector<int> seg, left;      // [n] current segment and steps left in it
  std::vector<int> done;           // [n] valid steps completed
  std::vector<int> active;         // compact list of running samples
  std::vector<unsigned char> hit;  // [n] rollout ended invalid
  std::vector<double> loss;        // [n]
  std::vector<int> order;          // [n]
  std::vector<double> z;           // standard normals of one iteration
  // Gaussians and the best sequence.
  std::vector<double> mu_u, sig_u, mu_t, sig_t;  // [nt][C], [nt]
  std::vector<double> best_u;                    // [nt][C]
  std::vector<int> best_steps;                   // [nt]
  // Per-chunk results of a rollout split over a pool (rollout_best).
  std::vector<std::int64_t> chunk_steps;
  std::vector<unsigned char> chunk_valid;
  bool any_valid_step = false;  // some rollout of this solve made ≥ 1 valid step

  void prepare(int n_sample, int n_t) {
    n = n_sample;
    nt = n_t;
    auto grow = [](auto& v, std::size_t sz) {
      if (v.size() < sz) v.resize(sz);
    };
    const auto N = static_cast<std::size_t>(n_sample), T = static_cast<std::size_t>(n_t);
    grow(x, D * N);
    grow(u, T * C * N);
    grow(t, T * N);
    grow(steps, T * N);
    grow(seg, N);
    grow(left, N);
    grow(done, N);
    grow(active, N);
    grow(hit, N);
    grow(loss, N);
    grow(order, N);
    grow(z, N * T * (C + 1) + 1);
    grow(mu_u, T * C);
    grow(sig_u, T * C);
    grow(mu_t, T);
    grow(sig_t, T);
    grow(best_u, T * C);
    grow(best_steps, T);
  }
  double& U(int s, int c, int i) { return u[(static_cast<std::size_t>(s) * C + c) * n + i]; }
  int& Steps(int s, int i) { return steps[static_cast<std::size_t>(s) * n + i]; }
  double& T(int s, int i) { return t[static_cast<std::size_t>(s) * n + i]; }
};

namespace steer_detail {

// n standard normals into z, two per Box–Muller draw (half the log/sqrt of Rng::normal()).
inline void fill_normals(Rng& rng, double* z, std::size_t n) {
  std::size_t k = 0;
  while (k < n) {
    double u1 = rng.uniform01();
    while (u1 <= 0.0) u1 = rng.uniform01();
    const double u2 = rng.uniform01();
    const double r = std::sqrt(-2.0 * std::log(u1)), a = 2.0 * kPi * u2;
    z[k++] = r * std::cos(a);
    if (k < n) z[k++] = r * std::sin(a);
  }
}

inline int duration_steps(double t, double dt) {
  // floor(t/dt), robust to t/dt landing a hair below an integer (0.2/0.02 = 9.999…).
  return static_cast<int>(std::floor(t / dt + 1e-9));
}

// Rolls out sequences [i0, i1) of scratch (u, steps) from x0: fills x (final states), loss,
// hit, done of those samples. Returns the number of integration steps simulated; `any_valid`
// is set when one of them made a valid step. Sample-major: each sequence runs to its end with
// its state in registers, then the next (the fastest order measured, see
// docs/benchmarks/steer.md); the step is exactly propagate<S>'s (euler_step_valid<S>). Samples
// touch only their own slots, so disjoint ranges may run on different threads.
template <System S>
std::int64_t rollout_range_scalar(const World& w, const typename S::State& x0,
                                  const typename S::State& target, const CemSettings& c,
                                  SteerScratch<S>& sc, int i0, int i1, bool& any_valid) {
  constexpr int D = S::kStateDim, C = S::kControlDim;
  const int n = sc.n, nt = sc.nt;
  double* X = sc.x.data();
  const double r = c.converge_r;
  std::int64_t simulated = 0;
  for (int i = i0; i < i1; ++i) {
    typename S::State x = x0;
    StepCache<S> cx = step_cache<S>(x0), c_next{};
    int done = 0;
    bool hit = false, stop = false;
    for (int s = 0; s < nt && !stop; ++s) {
      const int steps = sc.Steps(s, i);
      if (steps == 0) continue;
      typename S::Control u;
      for (int q = 0; q < C; ++q) u[q] = sc.U(s, q, i);
      for (int k = 0; k < steps; ++k) {
        typename S::State next;
        ++simulated;
        if (!euler_step_valid<S>(x, cx, u, S::kDt, w, next, c_next)) {
          hit = stop = true;
          break;
        }
        x = next;
        cx = c_next;
        ++done;
        if (steer_loss_below<S>(x, target, c, r)) {
          stop = true;
          break;
        }
      }
    }
    for (int d = 0; d < D; ++d) X[d * n + i] = x[d];
    sc.done[i] = done;
    sc.hit[i] = hit;
    sc.loss[i] = steer_loss<S>(x, target, c) + (hit ? c.collision_penalty : 0.0);
    any_valid |= done > 0;
  }
  return simulated;
}

// Lanes whose state may have loss < r: a superset, steer_loss_below decides per lane. Weighted
// losses: the sum of the terms of the components that are not angles, each computed as the
// scalar loss computes it; the angle terms are ≥ 0, and adding them never lowers a rounded sum.
// A metric with a bound (kDistanceBoundDims): its leading terms, steer_loss_below's rejection.
template <System S>
simd::mask4 steer_loss_maybe_below_lanes(const simd::f64x4* x, const typename S::State& target,
                                         const CemSettings& c, double r) {
  if (c.loss == LossKind::WeightedL2 || c.loss == LossKind::WeightedL1) {
    const bool l2 = c.loss == LossKind::WeightedL2;
    simd::f64x4 l{};
    for (int i = 0; i < S::kStateDim; ++i) {
      if (S::kIsAngle[i]) continue;
      const simd::f64x4 d = x[i] - target[i];
      l += l2 ? steer_weight<S>(c, i) * d * d : steer_weight<S>(c, i) * simd::abs(d);
    }
    return l2 ? l < r * r : l < r;
  }
  if constexpr (kDistanceBoundDims < S >> 0) {
    if (c.loss == LossKind::Metric) {
      simd::f64x4 dp{};
      for (int i = 0; i < kDistanceBoundDims<S>; ++i) dp += (x[i] - target[i]) * (x[i] - target[i]);
      return dp < r * r;
    }
  }
  return ~simd::mask4{};
}

// rollout_range_scalar with four samples per register, for systems with a lane step: each lane
// runs one sample, and a lane whose sample ends takes the next one of [i0, i1), so the lanes
// stay busy although rollouts end at different steps. Lane j computes exactly what the scalar
// kernel computes for its sample (HasLaneStep), so results do not depend on which lane or
// chunk a sample ran in.
template <System S>
requires HasLaneStep<S> std::int64_t rollout_range_lanes(const World& w,
                                                         const typename S::State& x0,
                                                         const typename S::State& target,
                                                         const CemSettings& c, SteerScratch<S>& sc,
                                                         int i0, int i1, bool& any_valid) {
  constexpr int D = S::kStateDim, C = S::kControlDim, L = simd::kLanes;
  using V = simd::f64x4;
  const int n = sc.n, nt = sc.nt;
  double* X = sc.x.data();
  const double r = c.converge_r;
  V x[D], u[C], next[D];
  int sample[L], seg[L], left[L], done[L];
  int pending = i0, running = 0;
  auto finish = [&](int i, const typename S::State& xs, int n_done, bool hit) {
    for (int d = 0; d < D; ++d) X[d * n + i] = xs[d];
    sc.done[i] = n_done;
    sc.hit[i] = hit;
    sc.loss[i] = steer_loss<S>(xs, target, c) + (hit ? c.collision_penalty : 0.0);
    any_valid |= n_done > 0;
  };
  // Puts the next sample with at least one step into lane j (samples without are finished at
  // x0); false when none is left.
  auto load = [&](int j) {
    while (pending < i1) {
      const int i = pending++;
      int s = 0;
      while (s < nt && sc.Steps(s, i) == 0) ++s;
      if (s == nt) {
        finish(i, x0, 0, false);
        continue;
      }
      sample[j] = i;
      seg[j] = s;
      left[j] = sc.Steps(s, i);
      done[j] = 0;
      for (int d = 0; d < D; ++d) x[d][j] = x0[d];
      for (int q = 0; q < C; ++q) u[q][j] = sc.U(s, q, i);
      return true;
    }
    sample[j] = -1;
    return false;
  };
  // The obstacles within reach of the running lanes (LaneObstacles), updated as they move.
  LaneObstacles<S> near;
  bool occupied[L];

  // Lanes left without a sample still step (their results are ignored): give them x0.
  for (int d = 0; d < D; ++d) x[d] = simd::broadcast(x0[d]);
  for (int q = 0; q < C; ++q) u[q] = V{};
  for (int j = 0; j < L; ++j) running += load(j);
  // The lane step cache (HasLaneStepCache) follows x; after a lane takes a new sample it is
  // recomputed for all lanes (a function of the state alone: the same bits).
  LaneStepper<S> stepper;
  stepper.reset(x);
  std::int64_t simulated = 0;
  while (running > 0) {
    if (near.step_due()) {
      for (int j = 0; j < L; ++j) occupied[j] = sample[j] >= 0;
      near.update(w, x, occupied);
    }
    const simd::mask4 valid = stepper.step(x, u, near.boxes(), next);
    stepper.advance(valid);
    for (int d = 0; d < D; ++d) x[d] = simd::select(valid, next[d], x[d]);  // invalid: keep
    bool reloaded = false;
    const simd::mask4 maybe = steer_loss_maybe_below_lanes<S>(x, target, c, r);
    for (int j = 0; j < L; ++j) {
      const int i = sample[j];
      if (i < 0) continue;
      ++simulated;
      bool end = false, hit = false;
      if (!valid[j]) {
        end = hit = true;
      } else {
        ++done[j];
        if (maybe[j] && steer_loss_below<S>(lane_state<S>(x, j), target, c, r)) {
          end = true;
        } else if (--left[j] == 0) {
          int s2 = seg[j] + 1;
          while (s2 < nt && sc.Steps(s2, i) == 0) ++s2;
          if (s2 >= nt) {
            end = true;
          } else {
            seg[j] = s2;
            left[j] = sc.Steps(s2, i);
            for (int q = 0; q < C; ++q) u[q][j] = sc.U(s2, q, i);
          }
        }
      }
      if (end) {
        finish(i, lane_state<S>(x, j), done[j], hit);
        if (load(j)) {
          reloaded = true;
          near.expire();  // the lane starts again at x0
        } else
          --running;
      }
    }
    if (reloaded) stepper.reset(x);
  }
  return simulated;
}

// Rolls out sequences [i0, i1): the lane kernel where the system has one, else the scalar one.
template <System S>
std::int64_t rollout_range(const World& w, const typename S::State& x0,
                           const typename S::State& target, const CemSettings& c,
                           SteerScratch<S>& sc, int i0, int i1, bool& any_valid) {
  if constexpr (HasLaneStep<S>)
    return rollout_range_lanes<S>(w, x0, target, c, sc, i0, i1, any_valid);
  else
    return rollout_range_scalar<S>(w, x0, target, c, sc, i0, i1, any_valid);
}

// All n sequences in scratch, on the calling thread.
template <System S>
std::int64_t rollout(const World& w, const typename S::State& x0, const typename S::State& target,
                     const CemSettings& c, SteerScratch<S>& sc) {
  bool any_valid = false;
  const std::int64_t simulated = rollout_range<S>(w, x0, target, c, sc, 0, sc.n, any_valid);
  sc.any_valid_step |= any_valid;
  return simulated;
}

// Lock-step variant: all running samples advance one integration step at a time over the SoA
// state and a compact list of running samples. Same results as rollout(). Where rollouts are
// long, interleaving samples defeats branch prediction in the collision loops, so only a system
// that asks for it (kRolloutLockStep) uses it; bench_steer times both.
template <System S>
std::int64_t rollout_lockstep(const World& w, const typename S::State& x0,
                              const typename S::State& target, const CemSettings& c,
                              SteerScratch<S>& sc) {
  constexpr int D = S::kStateDim, C = S::kControlDim;
  const int n = sc.n, nt = sc.nt;
  double* X = sc.x.data();
  int na = 0;
  for (int i = 0; i < n; ++i) {
    for (int d = 0; d < D; ++d) X[d * n + i] = x0[d];
    sc.hit[i] = 0;
    sc.done[i] = 0;
    int s = 0;
    while (s < nt && sc.Steps(s, i) == 0) ++s;
    sc.seg[i] = s;
    if (s < nt) {
      sc.left[i] = sc.Steps(s, i);
      sc.active[na++] = i;
    }
  }
  std::int64_t simulated = 0;
  const double r = c.converge_r;
  while (na > 0) {
    simulated += na;
    int k = 0;
    for (int j = 0; j < na; ++j) {
      const int i = sc.active[j];
      typename S::State xi;
      for (int d = 0; d < D; ++d) xi[d] = X[d * n + i];
      typename S::Control ui;
      const int s = sc.seg[i];
      for (int q = 0; q < C; ++q) ui[q] = sc.U(s, q, i);
      euler_step<S>(xi, ui, S::kDt);
      if (!is_valid<S>(xi, w)) {
        sc.hit[i] = 1;
        continue;
      }
      for (int d = 0; d < D; ++d) X[d * n + i] = xi[d];
      ++sc.done[i];
      if (steer_loss_below<S>(xi, target, c, r)) continue;
      if (--sc.left[i] == 0) {
        int s2 = s + 1;
        while (s2 < nt && sc.Steps(s2, i) == 0) ++s2;
        if (s2 >= nt) continue;
        sc.seg[i] = s2;
        sc.left[i] = sc.Steps(s2, i);
      }
      sc.active[k++] = i;
    }
    na = k;
  }
  for (int i = 0; i < n; ++i) {
    typename S::State xi;
    for (int d = 0; d < D; ++d) xi[d] = X[d * n + i];
    sc.loss[i] = steer_loss<S>(xi, target, c) + (sc.hit[i] ? c.collision_penalty : 0.0);
    sc.any_valid_step |= sc.done[i] > 0;
  }
  return simulated;
}

// The kernel CEM and shooting use. Without a pool, the one the system asks for
// (kRolloutLockStep: lock-step; otherwise sample-major). With a pool
// (one steer at a time, as in MPC-MPNetPath) always sample-major, its samples split into chunks
// that the workers take in turn, so the result cannot depend on the pool's size even where the
// compiler contracts the two kernels' arithmetic differently: every sample runs the same code
// and lands in its own slots.
template <System S>
std::int64_t rollout_best(const World& w, const typename S::State& x0,
                          const typename S::State& target, const CemSettings& c,
                          SteerScratch<S>& sc, ThreadPool* pool = nullptr) {
  if (pool && (pool->size() == 1 || sc.n == 1)) return rollout<S>(w, x0, target, c, sc);
  if (pool) {
    // Several chunks per worker: rollouts end early at obstacles, so lengths vary.
    const int chunks = std::min(sc.n, 4 * pool->size());
    if (sc.chunk_steps.size() < static_cast<std::size_t>(chunks)) {
      sc.chunk_steps.resize(static_cast<std::size_t>(chunks));
      sc.chunk_valid.resize(static_cast<std::size_t>(chunks));
    }
    pool->parallel_for(static_cast<std::size_t>(chunks), [&](std::size_t k, int) {
      const int i0 = static_cast<int>(static_cast<std::int64_t>(sc.n) * k / chunks);
      const int i1 = static_cast<int>(static_cast<std::int64_t>(sc.n) * (k + 1) / chunks);
      bool any_valid = false;
      sc.chunk_steps[k] = rollout_range<S>(w, x0, target, c, sc, i0, i1, any_valid);
      sc.chunk_valid[k] = any_valid;
    });
    std::int64_t simulated = 0;
    for (int k = 0; k < chunks; ++k) {
      simulated += sc.chunk_steps[static_cast<std::size_t>(k)];
      sc.any_valid_step |= sc.chunk_valid[static_cast<std::size_t>(k)] != 0;
    }
    return simulated;
  }
  if constexpr (kRolloutLockStep<S>)
    return rollout_lockstep<S>(w, x0, target, c, sc);
  else
    return rollout<S>(w, x0, target, c, sc);
}

// Builds the edge from the best sequence (scratch best_u/best_steps, `best_done` valid steps):
// replays it with propagate<S> and keeps the lowest-loss prefix.
template <System S>
void build_edge(const World& w, const CemSettings& c, SteerScratch<S>& sc, int best_done,
                SteerEdge<S>& e) {
  constexpr int C = S::kControlDim;
  e.segments.clear();
  typename S::State x = e.start;
  int remaining = best_done;
  double best = std::numeric_limits<double>::infinity();
  std::size_t keep = 0;
  for (int s = 0; s < sc.nt && remaining > 0; ++s) {
    const int want = std::min(sc.best_steps[s], remaining);
    if (want == 0) continue;
    remaining -= want;
    typename S::Control u;
    for (int q = 0; q < C; ++q) u[q] = sc.best_u[static_cast<std::size_t>(s) * C + q];
    const int got = propagate<S>(x, u, want, w);
    if (got > 0) {
      SteerSegment<S> seg;
      clip_control<S>(u);
      seg.control = u;
      seg.steps = got;
      seg.duration = got * S::kDt;
      seg.state = x;
      e.segments.push_back(seg);
      const double l = steer_loss<S>(x, e.target, c);
      if (l < best) {
        best = l;
        keep = e.segments.size();
      }
    }
    if (got < want) break;  // cannot happen (the rollout used the same arithmetic); be safe
  }
  e.segments.resize(keep);
  if (keep > 0) {
    e.end_state = e.segments.back().state;
    e.loss = best;
    e.valid = true;
    e.status = SteerStatus::Ok;
  } else {
    e.end_state = e.start;
    e.loss = steer_loss<S>(e.start, e.target, c);
    e.valid = false;
    e.status = sc.any_valid_step ? SteerStatus::NoProgress : SteerStatus::NoValidMotion;
  }
  e.distance = S::distance(e.end_state, e.target);
}

// Input checks shared by CEM and shooting; false when the edge is already final.
template <System S>
bool begin_edge(const World& w, const typename S::State& start, const typename S::State& target,
                const CemSettings& c, SteerEdge<S>& e) {
  e.start = start;
  e.target = target;
  e.segments.clear();
  e.end_state = start;
  e.valid = false;
  e.iterations = 0;
  e.rollouts = 0;
  e.steps_simulated = 0;
  e.loss = e.distance = std::numeric_limits<double>::infinity();
  for (int i = 0; i < S::kStateDim; ++i)
    if (!std::isfinite(start[i]) || !std::isfinite(target[i])) {
      e.status = SteerStatus::NonFinite;
      return false;
    }
  e.loss = steer_loss<S>(start, target, c);
  e.distance = S::distance(start, target);
  if (!is_valid<S>(start, w)) {
    e.status = SteerStatus::StartInvalid;
    return false;
  }
  if (!S::in_bounds(target)) {
    e.status = SteerStatus::TargetOutOfBounds;
    return false;
  }
  if (e.loss < c.converge_r) {
    e.status = SteerStatus::AtTarget;
    return false;
  }
  return true;
}

template <System S>
void keep_best(SteerScratch<S>& sc, int i) {
  constexpr int C = S::kControlDim;
  for (int s = 0; s < sc.nt; ++s) {
    for (int q = 0; q < C; ++q) sc.best_u[static_cast<std::size_t>(s) * C + q] = sc.U(s, q, i);
    sc.best_steps[s] = sc.Steps(s, i);
  }
}

}  // namespace steer_detail

}  // namespace mpcmpnet
