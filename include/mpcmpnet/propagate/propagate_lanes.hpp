#pragma once
// Up to four constant-control propagations at once, one per register lane (system.hpp,
// HasLaneStep): stage 3 of the MPC-MPNet planners propagates a batch of random SST edges, and
// one lane step costs little more than one scalar step. Every lane computes exactly what
// propagate_until<S> computes for its edge (the lane step is the scalar step bit for bit), so
// the states, step counts and goal tests are the scalar ones and plans do not change.
#include <algorithm>
#include <span>

#include "mpcmpnet/core/simd.hpp"
#include "mpcmpnet/propagate/propagate.hpp"
#include "mpcmpnet/systems/system.hpp"

namespace mpcmpnet {

// Systems that can tell, four lanes at a time, which states may lie within r of a state: a
// superset, in_goal_region decides per lane. Without it every lane is tested exactly.
template <class S>
concept HasGoalLanes = requires(const simd::f64x4* x, const typename S::State& g, double r) {
  { S::maybe_within_lanes(x, g, r) } -> std::same_as<simd::mask4>;
};

// The obstacles that some lane can touch within the next kWindow steps (S::box_reachable from
// the lanes' current states), recomputed every kWindow steps and whenever a lane jumps: the
// lane step then tests a handful of boxes instead of the world's. A box left out cannot be
// touched before the next update, so the step's masks, and every result, are unchanged. A long
// edge can reach every obstacle of its world; a few steps reach one or two (the window's
// choice: docs/PLANNERS.md).
template <System S>
requires HasLaneStep<S>
class LaneObstacles {
 public:
  // S::kLaneObstacleWindow where a system sets it, else 8.
  static constexpr int kWindow = [] {
    if constexpr (requires { S::kLaneObstacleWindow; })
      return static_cast<int>(S::kLaneObstacleWindow);
    else
      return 8;
  }();

  // Whether the window is used up (then update before the next step); counts one step.
  bool step_due() { return left_-- <= 0; }
  void expire() { left_ = 0; }

  // The boxes reachable in kWindow steps from lane j of x, for the lanes j with lanes[j] set.
  void update(const World& w, const simd::f64x4* x, const bool* lanes) {
    typename S::State xs[simd::kLanes];
    int n_lanes = 0;
    for (int j = 0; j < simd::kLanes; ++j)
      if (lanes[j]) xs[n_lanes++] = lane_state<S>(x, j);
    n_ = 0;
    bool all = false;
    for (const Box& b : w.boxes) {
      bool reachable = false;
      for (int j = 0; j < n_lanes && !reachable; ++j)
        reachable = S::box_reachable(xs[j], kWindow, S::kDt, b);
      if (!reachable) continue;
      if (n_ == kMax) {
        all = true;  // too many: test them all
        break;
      }
      near_[n_++] = b;
    }
    boxes_ = all ? std::span<const Box>(w.boxes) : std::span<const Box>(near_, n_);
    left_ = kWindow - 1;  // this step is the window's first
  }

  std::span<const Box> boxes() const { return boxes_; }

 private:
  static constexpr int kMax = 64;
  Box near_[kMax];
  int n_ = 0, left_ = 0;
  std::span<const Box> boxes_;
};

// One edge of a lane propagation: in, its start, (unclipped) control and step count; out, its
// last valid state, the valid steps completed and whether the goal test stopped it.
template <System S>
struct LaneEdge {
  typename S::State x{};
  typename S::Control u{};
  int steps = 0;
  bool reached = false;
};

// propagate_until<S>(e.x, e.u, e.steps, w, in_goal_region<S>(·, *goal), e.reached) for each of
// the 1–4 edges (goal null: no goal test, as propagate<S>); e.steps becomes the valid steps (an
// edge asking for none is left as it is).
template <System S>
requires HasLaneStep<S>
void propagate_lanes(std::span<LaneEdge<S>> edges, const World& w, const typename S::State* goal) {
  constexpr int D = S::kStateDim, C = S::kControlDim, L = simd::kLanes;
  using V = simd::f64x4;
  const int n = static_cast<int>(edges.size());
  if (n <= 0) return;
  V x[D], u[C], next[D];
  int left[L], done[L];
  bool running[L];
  for (int j = 0; j < L; ++j) {
    const LaneEdge<S>& e = edges[std::min(j, n - 1)];  // spare lanes repeat the last edge
    typename S::Control uc = e.u;
    clip_control<S>(uc);
    for (int d = 0; d < D; ++d) x[d][j] = e.x[d];
    for (int q = 0; q < C; ++q) u[q][j] = uc[q];
    left[j] = j < n ? e.steps : 0;
    done[j] = 0;
    running[j] = left[j] > 0;
    if (j < n) edges[j].reached = false;
  }
  LaneObstacles<S> near;

  LaneStepper<S> stepper;
  stepper.reset(x);
  int n_running = 0;
  for (int j = 0; j < L; ++j) n_running += running[j];
  while (n_running > 0) {
    if (near.step_due()) near.update(w, x, running);
    const simd::mask4 valid = stepper.step(x, u, near.boxes(), next);
    // Lanes that stopped keep their last valid state (and cache).
    simd::mask4 take{};
    for (int j = 0; j < L; ++j) take[j] = running[j] && valid[j] ? -1 : 0;
    for (int d = 0; d < D; ++d) x[d] = simd::select(take, next[d], x[d]);
    stepper.advance(take);
    simd::mask4 maybe = ~simd::mask4{};
    if constexpr (HasGoalLanes<S>)
      if (goal) maybe = S::maybe_within_lanes(x, *goal, S::kGoalRadius);
    for (int j = 0; j < L; ++j) {
      if (!running[j]) continue;
      bool end = false;
      if (!valid[j]) {
        end = true;
      } else {
        ++done[j];
        if (goal && maybe[j] && in_goal_region<S>(lane_state<S>(x, j), *goal)) {
          edges[j].reached = true;
          end = true;
        } else if (--left[j] == 0) {
          end = true;
        }
      }
      if (end) {
        running[j] = false;
        --n_running;
        edges[j].x = lane_state<S>(x, j);
        edges[j].steps = done[j];
      }
    }
  }
}

}  // namespace mpcmpnet
