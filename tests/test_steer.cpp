// CEM-MPC steering (docs/PLANNERS.md), random shooting, batches and the thread pool.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <numeric>
#include <stdexcept>
#include <thread>
#include <vector>

#include "mpcmpnet/core/thread_pool.hpp"
#include "mpcmpnet/planners/presets.hpp"
#include "mpcmpnet/propagate/propagate.hpp"
#include "mpcmpnet/propagate/propagate_lanes.hpp"
#include "mpcmpnet/steer/batch.hpp"
#include "mpcmpnet/steer/cem.hpp"
#include "mpcmpnet/world/generate.hpp"
#include "systems_fixture.hpp"

using namespace mpcmpnet;

namespace {

template <class S>
typename S::State valid_state(const World& w, Rng& r) {
  for (;;) {
    auto x = S::sample_state(r);
    if (is_valid<S>(x, w)) return x;
  }
}

// A target reachable from `start` with one constant control: the state after propagating a
// random control for 0.1–0.3 s (fewer steps if the motion goes invalid).
template <class S>
typename S::State reachable_target(const typename S::State& start, const World& w, Rng& r) {
  auto x = start;
  // 0.1–0.3 s; the dynamic car's state changes slowly (|v| ≤ 1, v̇ ≤ 0.5), so 0.5–1.5 s there.
  const double t = r.uniform(0.1, 0.3) * (std::is_same_v<S, DynCar> ? 5.0 : 1.0);
  propagate<S>(x, sample_control<S>(r), static_cast<int>(t / S::kDt), w);
  return x;
}

// Replays an edge with propagate<S>: every segment fully valid, end states bit-identical.
template <class S>
void expect_edge_replays(const SteerEdge<S>& e, const World& w) {
  auto x = e.start;
  for (std::size_t k = 0; k < e.segments.size(); ++k) {
    const auto& seg = e.segments[k];
    ASSERT_GE(seg.steps, 1);
    EXPECT_DOUBLE_EQ(seg.duration, seg.steps * S::kDt);
    for (int q = 0; q < S::kControlDim; ++q) {
      EXPECT_GE(seg.control[q], S::kControlLo[q]);
      EXPECT_LE(seg.control[q], S::kControlHi[q]);
    }
    const int got = propagate<S>(x, seg.control, seg.steps, w);
    ASSERT_EQ(got, seg.steps) << "segment " << k << " collides or leaves the bounds";
    for (int i = 0; i < S::kStateDim; ++i) ASSERT_EQ(x[i], seg.state[i]) << "segment " << k;
  }
  for (int i = 0; i < S::kStateDim; ++i) EXPECT_EQ(e.end_state[i], x[i]);
  EXPECT_EQ(e.valid, !e.segments.empty());
  EXPECT_DOUBLE_EQ(e.distance, S::distance(e.end_state, e.target));
}

template <class S>
bool same_edge(const SteerEdge<S>& a, const SteerEdge<S>& b) {
  if (a.segments.size() != b.segments.size() || a.valid != b.valid || a.status != b.status ||
      a.loss != b.loss || a.end_state != b.end_state || a.iterations != b.iterations ||
      a.rollouts != b.rollouts || a.steps_simulated != b.steps_simulated)
    return false;
  for (std::size_t k = 0; k < a.segments.size(); ++k)
    if (a.segments[k].control != b.segments[k].control ||
        a.segments[k].steps != b.segments[k].steps || a.segments[k].state != b.segments[k].state)
      return false;
  return true;
}

// Success tolerance on the CEM loss for the obstacle-free reachability test, and the settings
// it uses: the Path parameters of cem_defaults with converge_r lowered below the tolerance (so CEM
// does not stop at 0.1) and, for the cart-pole, 4 elites and step size 0.8 (its Tree values):
// with the table's 2 elites and step size 1 the Gaussian collapses after one iteration and
// CEM does no better than shooting (measured: 10 vs 12 of 30 within 0.1; 30 vs 9 with these).
template <class S>
double reach_tolerance() {
  if constexpr (std::is_same_v<S, Acrobot>)
    return 0.02;
  else if constexpr (std::is_same_v<S, CartPole>)
    return 0.1;
  else if constexpr (std::is_same_v<S, Car>)
    return 0.005;
  else if constexpr (std::is_same_v<S, Quadrotor>)
    return 0.03;
  else {
    static_assert(std::is_same_v<S, DynCar>, "a new system needs its reach tolerance here");
    return 0.03;
  }
}
template <class S>
CemSettings reach_settings() {
  CemSettings c = cem_defaults<S>(SteerMode::Path);
  c.converge_r = std::min(c.converge_r, 1e-3);
  if constexpr (std::is_same_v<S, CartPole>) {
    c.n_elite = 4;
    c.step_size = 0.8;
  }
  return c;
}

}  // namespace

template <class S>
class SteerTest : public ::testing::Test {};
TYPED_TEST_SUITE(SteerTest, AllSystems, SystemNames);

TYPED_TEST(SteerTest, DefaultsAreValidForBothModes) {
  using S = TypeParam;
  for (SteerMode m : {SteerMode::Path, SteerMode::Tree}) {
    const CemSettings c = cem_defaults<S>(m);
    EXPECT_NO_THROW(validate_cem_settings(c, S::kStateDim, S::kControlDim, "test"));
  }
  CemSettings bad = cem_defaults<S>(SteerMode::Path);
  bad.n_elite = bad.n_sample + 1;
  EXPECT_THROW(validate_cem_settings(bad, S::kStateDim, S::kControlDim, "test"), Error);
  bad = cem_defaults<S>(SteerMode::Path);
  bad.mu_u.push_back(0);
  EXPECT_THROW(validate_cem_settings(bad, S::kStateDim, S::kControlDim, "test"), Error);
}

// CEM reaches an obstacle-free, reachable target far more often than random shooting with the
// same number of rollouts.
TYPED_TEST(SteerTest, CemBeatsRandomShootingOnReachableTargets) {
  using S = TypeParam;
  const World w = empty_world<S>();
  const CemSettings c = reach_settings<S>();
  const double tol = reach_tolerance<S>();
  Rng r(derive_seed(7, {1}));
  SteerScratch<S> sc;
  SteerEdge<S> e;
  const int trials = 30;
  int cem_ok = 0, shoot_ok = 0;
  double cem_loss = 0, shoot_loss = 0;
  for (int k = 0; k < trials; ++k) {
    const auto start = valid_state<S>(w, r);
    const auto target = reachable_target<S>(start, w, r);
    Rng rc(derive_seed(11, {static_cast<std::uint64_t>(k)}));
    cem_steer<S>(w, start, target, c, rc, sc, e);
    if (e.status == SteerStatus::AtTarget) continue;
    expect_edge_replays<S>(e, w);
    cem_ok += e.loss < tol;
    cem_loss += e.loss;
    const auto rollouts = static_cast<int>(e.rollouts);
    Rng rs(derive_seed(13, {static_cast<std::uint64_t>(k)}));
    random_shooting<S>(w, start, target, c, rollouts, rs, sc, e);
    expect_edge_replays<S>(e, w);
    EXPECT_LE(e.rollouts, rollouts);  // shooting stops early within converge_r
    shoot_ok += e.loss < tol;
    shoot_loss += e.loss;
  }
  ::testing::Test::RecordProperty("cem_successes", cem_ok);
  ::testing::Test::RecordProperty("shooting_successes", shoot_ok);
  std::printf("[%s] within %.3g: CEM %d/%d, shooting %d/%d; mean loss CEM %.4f shooting %.4f\n",
              S::kName, tol, cem_ok, trials, shoot_ok, trials, cem_loss / trials,
              shoot_loss / trials);
  EXPECT_GE(cem_ok, trials / 3);
  EXPECT_GE(cem_ok, shoot_ok + trials / 4);
  EXPECT_LT(cem_loss, shoot_loss);
}

// No returned edge collides: replay every edge (CEM Path/Tree, shooting) on a cluttered world.
TYPED_TEST(SteerTest, EdgesReplayCollisionFreeOnClutteredWorld) {
  using S = TypeParam;
  const World w = generate_world(S::kName, 0);
  ASSERT_FALSE(w.boxes.empty());
  Rng r(derive_seed(21, {2}));
  SteerScratch<S> sc;
  SteerEdge<S> e;
  int valid = 0, total = 0;
  for (SteerMode m : {SteerMode::Path, SteerMode::Tree}) {
    const CemSettings c = cem_defaults<S>(m);
    for (int k = 0; k < 12; ++k) {
      const auto start = valid_state<S>(w, r);
      // Alternate far random targets (many rollouts collide) and nearby reachable ones.
      const auto target = k % 2 ? S::sample_state(r) : reachable_target<S>(start, w, r);
      Rng rc(derive_seed(5, {static_cast<std::uint64_t>(k)}));
      cem_steer<S>(w, start, target, c, rc, sc, e);
      expect_edge_replays<S>(e, w);
      if (e.valid) {
        EXPECT_DOUBLE_EQ(e.loss, steer_loss<S>(e.end_state, target, c));
      }
      valid += e.valid;
      ++total;
      random_shooting<S>(w, start, target, c, 64, rc, sc, e);
      expect_edge_replays<S>(e, w);
    }
  }
  EXPECT_GE(valid, total / 2);
}

// The two rollout kernels (lock-step over the SoA state, sample-major) agree. Not asserted bit
// for bit: under GCC's default -ffp-contract=fast the same source may contract into FMAs
// differently in the two loops (measured: last-bit differences on the quadrotor).
TYPED_TEST(SteerTest, RolloutKernelsAgree) {
  using S = TypeParam;
  const World w = generate_world(S::kName, 0);
  const CemSettings c = cem_defaults<S>(SteerMode::Tree);
  Rng r(8);
  SteerScratch<S> a, b;
  for (int rep = 0; rep < 5; ++rep) {
    const auto start = valid_state<S>(w, r);
    const auto target = S::sample_state(r);
    a.prepare(32, c.n_t);
    b.prepare(32, c.n_t);
    for (int i = 0; i < 32; ++i)
      for (int s = 0; s < c.n_t; ++s) {
        for (int q = 0; q < S::kControlDim; ++q)
          a.U(s, q, i) = b.U(s, q, i) = r.uniform(S::kControlLo[q], S::kControlHi[q]);
        a.Steps(s, i) = b.Steps(s, i) = steer_detail::duration_steps(r.uniform(0, c.t_max), S::kDt);
      }
    EXPECT_EQ(steer_detail::rollout<S>(w, start, target, c, a),
              steer_detail::rollout_lockstep<S>(w, start, target, c, b));
    for (int i = 0; i < 32; ++i) {
      EXPECT_EQ(a.done[i], b.done[i]);
      EXPECT_EQ(a.hit[i], b.hit[i]);
      EXPECT_NEAR(a.loss[i], b.loss[i], 1e-9);
      for (int d = 0; d < S::kStateDim; ++d) EXPECT_NEAR(a.x[d * 32 + i], b.x[d * 32 + i], 1e-9);
    }
  }
}

// The systems with a lane step (four states per register, system.hpp HasLaneStep).
template <class S>
class LaneTest : public ::testing::Test {};
using LaneSystems = ::testing::Types<Quadrotor, Car, CartPole, Acrobot>;
TYPED_TEST_SUITE(LaneTest, LaneSystems);

// States that reach the lane step's corner cases: the quadrotor's velocities beyond the clip
// bounds and a zero quaternion (enforce_bounds' identity branch); the car's heading next to
// ±π, so the step wraps it; the cart-pole's velocities at their clip bounds; the acrobot's
// angles next to ±π and its velocities at their clip bounds.
template <class S>
typename S::State lane_test_state(Rng& r, int rep, int lane) {
  typename S::State x = S::sample_state(r);  // some collide: the step must say so
  if constexpr (std::is_same_v<S, Quadrotor>) {
    for (int i = 7; i < 13; ++i) x[i] *= 1.5;
    if (rep % 97 == 0 && lane == 1) x[3] = x[4] = x[5] = x[6] = 0.0;
  } else if constexpr (std::is_same_v<S, Acrobot>) {  // both angles wrap, velocities clip
    if (rep % 5 == 0)
      for (int a = 0; a < 2; ++a)
        x[a] = ((lane + a) % 2 ? kPi : -kPi) - ((lane + a) % 2 ? 1 : -1) * 1e-3 * r.uniform01();
    if (rep % 7 == 0) x[2 + lane % 2] = S::kStateHi[2] * (lane < 2 ? 1 : -1);
  } else {  // car, cart-pole (its velocities at the clip bounds too)
    if (rep % 5 == 0) x[2] = (lane % 2 ? kPi : -kPi) - (lane % 2 ? 1 : -1) * 1e-4 * r.uniform01();
    if constexpr (std::is_same_v<S, CartPole>)
      if (rep % 7 == 0)
        x[1 + 2 * (lane % 2)] = S::kStateHi[1 + 2 * (lane % 2)] * (lane < 2 ? 1 : -1);
  }
  return x;
}

// The lane step is the scalar Euler step bit for bit, valid and invalid states alike.
TYPED_TEST(LaneTest, LaneStepIsTheScalarStepBitForBit) {
  using S = TypeParam;
  const World w = generate_world(S::kName, 0);
  Rng r(21);
  int valid = 0, invalid = 0;
  for (int rep = 0; rep < 2000; ++rep) {
    typename S::State xs[4];
    typename S::Control us[4];
    for (int j = 0; j < 4; ++j) {
      xs[j] = lane_test_state<S>(r, rep, j);
      us[j] = sample_control<S>(r);
    }
    simd::f64x4 x[S::kStateDim], u[S::kControlDim], next[S::kStateDim];
    for (int d = 0; d < S::kStateDim; ++d)
      x[d] = simd::f64x4{xs[0][d], xs[1][d], xs[2][d], xs[3][d]};
    for (int q = 0; q < S::kControlDim; ++q)
      u[q] = simd::f64x4{us[0][q], us[1][q], us[2][q], us[3][q]};
    const simd::mask4 ok = step_valid_lanes<S>(x, u, S::kDt, w.boxes, next);
    for (int j = 0; j < 4; ++j) {
      typename S::State n;
      const StepCache<S> c = step_cache<S>(xs[j]);
      StepCache<S> cn{};
      const bool scalar_ok = euler_step_valid<S>(xs[j], c, us[j], S::kDt, w, n, cn);
      ASSERT_EQ(ok[j] != 0, scalar_ok) << "rep " << rep << " lane " << j;
      (scalar_ok ? valid : invalid)++;
      typename S::State enforced = xs[j];
      euler_step<S>(enforced, us[j], S::kDt);
      for (int d = 0; d < S::kStateDim; ++d) {
        ASSERT_EQ(std::memcmp(&next[d][j], &enforced[d], sizeof(double)), 0)
            << "rep " << rep << " lane " << j << " component " << d;
      }
    }
  }
  EXPECT_GT(valid, 1000);
  EXPECT_GT(invalid, 100);  // measured: quadrotor 189, car 1060, cart-pole 1670 of 8000
}

// The lane rollout kernel gives what the scalar kernel gives, bit for bit, on every range of
// samples (the chunks of a pool): Tree and Path settings, zero-step segments, targets close
// enough to converge.
TYPED_TEST(LaneTest, LaneRolloutsEqualScalarRollouts) {
  using S = TypeParam;
  const World w = generate_world(S::kName, 0);
  Rng r(22);
  int converged = 0, hits = 0;
  for (int rep = 0; rep < 120; ++rep) {
    CemSettings c = cem_defaults<S>(rep % 2 ? SteerMode::Path : SteerMode::Tree);
    const auto start = valid_state<S>(w, r);
    auto target = S::sample_state(r);
    if (rep % 3 == 0) {  // a target a few steps away
      target = start;
      target[0] += 0.02;
      c.converge_r = 0.1;
    }
    const int n = 32, i0 = rep % 7, i1 = n - rep % 5;
    SteerScratch<S> a, b;
    a.prepare(n, c.n_t);
    b.prepare(n, c.n_t);
    for (int i = 0; i < n; ++i)
      for (int s = 0; s < c.n_t; ++s) {
        for (int q = 0; q < S::kControlDim; ++q)
          a.U(s, q, i) = b.U(s, q, i) = r.uniform(S::kControlLo[q], S::kControlHi[q]);
        const int steps =
            r.uniform01() < 0.15 ? 0 : steer_detail::duration_steps(r.uniform(0, c.t_max), S::kDt);
        a.Steps(s, i) = b.Steps(s, i) = steps;
      }
    bool va = false, vb = false;
    const auto sa = steer_detail::rollout_range_scalar<S>(w, start, target, c, a, i0, i1, va);
    const auto sb = steer_detail::rollout_range_lanes<S>(w, start, target, c, b, i0, i1, vb);
    ASSERT_EQ(sa, sb) << "rep " << rep;
    ASSERT_EQ(va, vb);
    for (int i = i0; i < i1; ++i) {
      ASSERT_EQ(a.done[i], b.done[i]) << "rep " << rep << " sample " << i;
      ASSERT_EQ(a.hit[i], b.hit[i]);
      ASSERT_EQ(std::memcmp(&a.loss[i], &b.loss[i], sizeof(double)), 0);
      for (int d = 0; d < S::kStateDim; ++d) ASSERT_EQ(a.x[d * n + i], b.x[d * n + i]);
      converged += !a.hit[i] && a.loss[i] < c.converge_r;
      hits += a.hit[i];
    }
  }
  EXPECT_GT(converged, 10);
  EXPECT_GT(hits, 10);
}

// Four propagations per register (stage 3's batches) give what propagate_until gives for each
// edge, bit for bit: states, valid steps and goal stops, with and without the goal test, for
// 1–4 edges, zero-step edges and edges that collide.
TYPED_TEST(LaneTest, LanePropagationsEqualScalarPropagations) {
  using S = TypeParam;
  const World w = generate_world(S::kName, 0);
  Rng r(23);
  int reached = 0, hit = 0, full = 0;
  for (int rep = 0; rep < 400; ++rep) {
    const int n = 1 + rep % 4;
    const auto start0 = valid_state<S>(w, r);
    // A goal on the way of the first edge, now and then, so goal stops happen.
    typename S::State goal = S::sample_state(r);
    LaneEdge<S> lanes[4];
    for (int j = 0; j < n; ++j) {
      lanes[j].x = j == 0 || rep % 3 ? valid_state<S>(w, r) : start0;
      lanes[j].u = sample_control<S>(r);
      lanes[j].u[0] *= 1.2;  // beyond the bounds now and then: clipped as propagate clips
      lanes[j].steps = rep % 11 == 0 ? 0 : static_cast<int>(r.uniform_int(1, 800));
    }
    if (rep % 2 == 0) {
      auto x = lanes[0].x;
      propagate<S>(x, lanes[0].u, static_cast<int>(r.uniform_int(1, 400)), w);
      goal = x;
    }
    const bool with_goal = rep % 5 != 4;
    LaneEdge<S> scalar[4];
    std::copy(lanes, lanes + n, scalar);
    propagate_lanes<S>(std::span<LaneEdge<S>>(lanes, static_cast<std::size_t>(n)), w,
                       with_goal ? &goal : nullptr);
    for (int j = 0; j < n; ++j) {
      LaneEdge<S>& e = scalar[j];
      const int asked = e.steps;
      bool stopped = false;
      e.steps =
          with_goal
              ? propagate_until<S>(
                    e.x, e.u, e.steps, w,
                    [&](const typename S::State& y) { return in_goal_region<S>(y, goal); }, stopped)
              : propagate<S>(e.x, e.u, e.steps, w);
      ASSERT_EQ(lanes[j].steps, e.steps) << "rep " << rep << " lane " << j;
      ASSERT_EQ(lanes[j].reached, stopped) << "rep " << rep << " lane " << j;
      ASSERT_EQ(std::memcmp(lanes[j].x.data(), e.x.data(), sizeof(e.x)), 0)
          << "rep " << rep << " lane " << j;
      reached += stopped;
      hit += !stopped && e.steps < asked;
      full += asked > 0 && e.steps == asked;
    }
  }
  EXPECT_GT(reached, 20);
  EXPECT_GT(hit, 20);
  EXPECT_GT(full, 20);
}

// The four-lane goal test only rejects lanes that in_goal_region would reject too, and it does
// reject states far from the goal (else the scalar test would run every step for nothing).
TYPED_TEST(LaneTest, GoalLanesRejectOnlyStatesOutsideTheGoalRegion) {
  using S = TypeParam;
  if constexpr (HasGoalLanes<S>) {
    Rng r(29);
    int inside = 0, rejected = 0;
    for (int rep = 0; rep < 20000; ++rep) {
      const typename S::State g = S::sample_state(r);
      simd::f64x4 x[S::kStateDim];
      typename S::State xs[simd::kLanes];
      for (int j = 0; j < simd::kLanes; ++j) {
        // Near the goal (a small random offset in every component) or anywhere.
        xs[j] = S::sample_state(r);
        if (rep % 4 != 0) {
          const double scale = r.uniform(0.0, 0.3);
          for (int d = 0; d < S::kStateDim; ++d) xs[j][d] = g[d] + scale * (xs[j][d] - g[d]);
          S::project(xs[j]);
        }
        for (int d = 0; d < S::kStateDim; ++d) x[d][j] = xs[j][d];
      }
      const simd::mask4 maybe = S::maybe_within_lanes(x, g, S::kGoalRadius);
      for (int j = 0; j < simd::kLanes; ++j) {
        const bool in = in_goal_region<S>(xs[j], g);
        inside += in;
        rejected += !maybe[j];
        if (in) {
          ASSERT_TRUE(maybe[j]) << "rep " << rep << " lane " << j;
        }
      }
    }
    EXPECT_GT(inside, 1000);
    EXPECT_GT(rejected, 10000);
  } else {
    GTEST_SKIP() << S::kName << " has no four-lane goal test";
  }
}

TYPED_TEST(SteerTest, SameSeedSameEdge) {
  using S = TypeParam;
  const World w = generate_world(S::kName, 0);
  Rng r(3);
  const auto start = valid_state<S>(w, r);
  const auto target = S::sample_state(r);
  const CemSettings c = cem_defaults<S>(SteerMode::Tree);
  Rng a(99), b(99);
  const auto ea = cem_steer<S>(w, start, target, c, a);
  const auto eb = cem_steer<S>(w, start, target, c, b);
  EXPECT_TRUE(same_edge<S>(ea, eb));
}

// Batch results equal one-by-one results for the same seeds, with 1 and 2 threads.
TYPED_TEST(SteerTest, BatchEqualsOneByOneWhateverTheThreadCount) {
  using S = TypeParam;
  const World w = generate_world(S::kName, 0);
  Rng r(derive_seed(31, {4}));
  const int n = 24;
  std::vector<typename S::State> starts, targets;
  for (int i = 0; i < n; ++i) {
    starts.push_back(valid_state<S>(w, r));
    targets.push_back(i % 3 ? S::sample_state(r) : reachable_target<S>(starts.back(), w, r));
  }
  // Degenerate pairs inside a batch are handled like single calls.
  targets[5] = starts[5];
  const CemSettings c = cem_defaults<S>(SteerMode::Tree);
  const std::uint64_t seed = 1234;
  ThreadPool p1(1), p2(2);
  BatchSteer<S> b1(p1), b2(p2);
  std::vector<SteerEdge<S>> o1, o2, o2b;
  b1.cem(w, starts, targets, c, seed, o1);
  b2.cem(w, starts, targets, c, seed, o2);
  b2.cem(w, starts, targets, c, seed, o2b);  // reused scratch and output
  ASSERT_EQ(o1.size(), static_cast<std::size_t>(n));
  ASSERT_EQ(o2.size(), static_cast<std::size_t>(n));
  SteerScratch<S> sc;
  SteerEdge<S> e;
  for (int i = 0; i < n; ++i) {
    Rng rng(steer_pair_seed(seed, static_cast<std::uint64_t>(i)));
    cem_steer<S>(w, starts[i], targets[i], c, rng, sc, e);
    EXPECT_TRUE(same_edge<S>(e, o1[i])) << "pair " << i;
    EXPECT_TRUE(same_edge<S>(e, o2[i])) << "pair " << i;
    EXPECT_TRUE(same_edge<S>(e, o2b[i])) << "pair " << i;
  }
  EXPECT_EQ(o1[5].status, SteerStatus::AtTarget);
  std::vector<SteerEdge<S>> s1, s2;
  b1.shoot(w, starts, targets, c, 48, seed, s1);
  b2.shoot(w, starts, targets, c, 48, seed, s2);
  for (int i = 0; i < n; ++i) EXPECT_TRUE(same_edge<S>(s1[i], s2[i])) << "pair " << i;
  std::vector<typename S::State> fewer(starts.begin(), starts.begin() + 3);
  EXPECT_THROW(b2.cem(w, fewer, targets, c, seed, o1), Error);
}

// One steer with its rollouts shared by a pool (MPC-MPNetPath) gives the edge of the
// single-threaded sample-major kernel, whatever the pool's size; CEM and shooting, Path settings.
TYPED_TEST(SteerTest, PooledRolloutsGiveTheSameEdgeWhateverThePoolSize) {
  using S = TypeParam;
  const World w = generate_world(S::kName, 0);
  const CemSettings c = cem_defaults<S>(SteerMode::Path);
  Rng r(derive_seed(41, {2}));
  ThreadPool p1(1), p2(2), p3(3);
  SteerScratch<S> sc1, sc2, sc3;
  int valid = 0;
  for (int rep = 0; rep < 6; ++rep) {
    const auto start = valid_state<S>(w, r);
    const auto target = rep % 2 ? S::sample_state(r) : reachable_target<S>(start, w, r);
    SteerEdge<S> e1, e2, e3;
    Rng a(rep), b(rep), d(rep);
    cem_steer<S>(w, start, target, c, a, sc1, e1, &p1);
    cem_steer<S>(w, start, target, c, b, sc2, e2, &p2);
    cem_steer<S>(w, start, target, c, d, sc3, e3, &p3);
    EXPECT_TRUE(same_edge<S>(e1, e2)) << "cem, pair " << rep;
    EXPECT_TRUE(same_edge<S>(e1, e3)) << "cem, pair " << rep;
    EXPECT_GT(e1.steps_simulated, 0);
    valid += e1.valid;
    expect_edge_replays<S>(e2, w);
    Rng a2(rep), b2(rep);
    random_shooting<S>(w, start, target, c, 40, a2, sc1, e1, &p1);
    random_shooting<S>(w, start, target, c, 40, b2, sc2, e2, &p2);
    EXPECT_TRUE(same_edge<S>(e1, e2)) << "shooting, pair " << rep;
  }
  EXPECT_GT(valid, 0);
}

TYPED_TEST(SteerTest, DegenerateInputsGiveAClearResult) {
  using S = TypeParam;
  const World w = generate_world(S::kName, 0);
  const CemSettings c = cem_defaults<S>(SteerMode::Path);
  Rng r(41);
  const auto start = valid_state<S>(w, r);
  Rng rng(1);

  auto e = cem_steer<S>(w, start, start, c, rng);
  EXPECT_FALSE(e.valid);
  EXPECT_EQ(e.status, SteerStatus::AtTarget);
  EXPECT_TRUE(e.segments.empty());
  EXPECT_EQ(e.end_state, start);

  auto out = start;
  out[0] = S::kStateHi[0] + 1.0;
  e = cem_steer<S>(w, start, out, c, rng);
  EXPECT_FALSE(e.valid);
  EXPECT_EQ(e.status, SteerStatus::TargetOutOfBounds);

  // A start in collision (sampled until one collides), and one out of bounds.
  typename S::State bad;
  do {
    bad = S::sample_state(r);
  } while (!S::collides(bad, w));
  e = cem_steer<S>(w, bad, start, c, rng);
  EXPECT_FALSE(e.valid);
  EXPECT_EQ(e.status, SteerStatus::StartInvalid);
  SteerScratch<S> sc;
  random_shooting<S>(w, bad, start, c, 32, rng, sc, e);
  EXPECT_EQ(e.status, SteerStatus::StartInvalid);
  e = cem_steer<S>(w, out, start, c, rng);
  EXPECT_EQ(e.status, SteerStatus::StartInvalid);

  auto nan = start;
  nan[1] = std::nan("");
  e = cem_steer<S>(w, start, nan, c, rng);
  EXPECT_EQ(e.status, SteerStatus::NonFinite);
  EXPECT_FALSE(e.valid);

  // Zero durations: nothing can move, reported as no valid motion.
  CemSettings z = c;
  z.t_max = 0;
  const auto far = S::sample_state(r);
  e = cem_steer<S>(w, start, far, z, rng);
  if (e.status != SteerStatus::AtTarget) {
    EXPECT_FALSE(e.valid);
    EXPECT_EQ(e.status, SteerStatus::NoValidMotion);
    EXPECT_TRUE(e.segments.empty());
    EXPECT_EQ(e.end_state, start);
  }
  const auto j = steer_edge_to_json<S>(e);
  EXPECT_EQ(j["system"], S::kName);
  EXPECT_FALSE(j["valid"].template get<bool>());
}

TEST(ThreadPool, RunsEveryIndexOnceAndReusesWorkers) {
  for (int threads : {1, 2, 3}) {
    ThreadPool pool(threads);
    EXPECT_EQ(pool.size(), threads);
    for (int round = 0; round < 50; ++round) {
      const std::size_t n = static_cast<std::size_t>(round * 7 % 37);
      std::vector<std::atomic<int>> hits(n);
      std::atomic<bool> bad_worker{false};
      pool.parallel_for(n, [&](std::size_t i, int wk) {
        hits[i].fetch_add(1);
        if (wk < 0 || wk >= threads) bad_worker = true;
      });
      for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(hits[i].load(), 1);
      EXPECT_FALSE(bad_worker.load());
    }
  }
  ThreadPool def;
  EXPECT_GE(def.size(), 1);
}

// Workers spin, then sleep (thread_pool.hpp): calls that come while they spin, after they have
// gone to sleep, or while the caller has to wait for a slow worker all complete, every index once.
TEST(ThreadPool, SpinningAndSleepingWorkersServeEveryCall) {
  for (int threads : {2, 3}) {
    ThreadPool pool(threads);
    for (int round = 0; round < 120; ++round) {
      if (round % 10 == 0)
        std::this_thread::sleep_for(std::chrono::milliseconds(3));  // workers sleep
      const std::size_t n = static_cast<std::size_t>(1 + round % 9);
      std::vector<std::atomic<int>> hits(n);
      pool.parallel_for(n, [&](std::size_t i, int) {
        if (round % 7 == 0 && i == 0)
          std::this_thread::sleep_for(std::chrono::milliseconds(2));  // caller waits
        hits[i].fetch_add(1);
      });
      for (std::size_t i = 0; i < n; ++i)
        ASSERT_EQ(hits[i].load(), 1) << "round " << round << " index " << i;
    }
  }
}

// Back-to-back calls of growing and shrinking size: a worker that still holds the previous
// call's exhausted (call, index) must not claim an index of the next call (every index of
// every call runs exactly once, on the right call's function).
TEST(ThreadPool, BackToBackCallsOfChangingSizeRunEachIndexOnce) {
  ThreadPool pool(2);
  std::vector<int> hits(8);
  for (int round = 0; round < 200000; ++round) {
    const std::size_t n = static_cast<std::size_t>(2 + round % 5);
    std::fill(hits.begin(), hits.end(), 0);
    pool.parallel_for(n, [&, round](std::size_t i, int) {
      if (i < hits.size()) hits[i] += 1 + round % 3;
    });
    for (std::size_t i = 0; i < hits.size(); ++i)
      ASSERT_EQ(hits[i], i < n ? 1 + round % 3 : 0) << "round " << round << " index " << i;
  }
}

TEST(ThreadPool, PropagatesExceptionsAndStaysUsable) {
  ThreadPool pool(2);
  EXPECT_THROW(pool.parallel_for(100,
                                 [](std::size_t i, int) {
                                   if (i == 17) throw std::runtime_error("boom");
                                 }),
               std::runtime_error);
  std::atomic<int> sum{0};
  pool.parallel_for(10, [&](std::size_t i, int) { sum += static_cast<int>(i); });
  EXPECT_EQ(sum.load(), 45);
  EXPECT_THROW(pool.parallel_for(
                   4, [&](std::size_t, int) { pool.parallel_for(2, [](std::size_t, int) {}); }),
               std::logic_error);
}

TEST(SteerMode, ParsesNames) {
  EXPECT_EQ(parse_steer_mode("path", "--mode"), SteerMode::Path);
  EXPECT_EQ(parse_steer_mode("tree", "--mode"), SteerMode::Tree);
  EXPECT_THROW(parse_steer_mode("Tree", "--mode"), Error);
}
