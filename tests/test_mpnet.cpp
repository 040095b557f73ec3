// MPC-MPNetPath / MPC-MPNetTree logic with stand-in samplers (no networks needed): a
// goal-directed sampler, and a useless one that stage-wise exploration must overcome.
#include <gtest/gtest.h>

#include "mpcmpnet/plan/verify.hpp"
#include "mpcmpnet/planners/mpnet.hpp"
#include "mpcmpnet/planners/presets.hpp"
#include "mpcmpnet/planners/sst.hpp"
#include "mpcmpnet/planners/uninformed_sampler.hpp"
#include "mpcmpnet/world/generate.hpp"
#include "planning_fixture.hpp"
#include "systems_fixture.hpp"

using namespace mpcmpnet;

namespace {

// G(x, goal) = a point a fraction of the way from x to the goal (angles on the circle), plus
// noise; D = the metric distance. A crude but informative sampler.
template <class S>
class TowardsGoalSampler : public LearnedSampler<S> {
 public:
  using State = typename S::State;
  void sample(std::span<const State> x, const State& goal, std::span<State> out,
              std::uint64_t seed) override {
    Rng r(seed);
    for (std::size_t i = 0; i < x.size(); ++i) {
      State y = x[i];
      for (int k = 0; k < S::kStateDim; ++k)
        y[k] += (0.3 + 0.2 * r.uniform01()) * state_difference<S>(goal, x[i], k);
      S::project(y);
      out[i] = y;
    }
  }
  void score(std::span<const State> x, const State& goal, std::span<double> out) override {
    for (std::size_t i = 0; i < x.size(); ++i) out[i] = S::distance(x[i], goal);
  }
};

// TowardsGoalSampler with a controller C that draws SST's random controls and durations: the
// controller's rollouts then grow the tree as stage 3 does, through the learned stage's path.
template <class S>
class ControllerSampler : public TowardsGoalSampler<S> {
 public:
  using State = typename S::State;
  bool has_controller() const override { return true; }
  void sample_controls(std::span<const State> x, const State&, std::span<typename S::Control> u,
                       std::span<int> steps, std::uint64_t seed) override {
    Rng r(seed);
    for (std::size_t i = 0; i < x.size(); ++i) {
      u[i] = sample_control<S>(r);
      steps[i] = static_cast<int>(r.uniform_int(S::kSstMinSteps, S::kSstMaxSteps));
    }
    ++calls;
  }
  void sample_controls_towards(std::span<const State> x, std::span<const State>,
                               std::span<typename S::Control> u, std::span<int> steps,
                               std::uint64_t seed) override {
    sample_controls(x, x[0], u, steps, seed);
    ++towards;
  }
  int calls = 0, towards = 0;
};

// Uniform random states and no estimate at all: carries no information about the problem.
template <class S>
class UselessSampler : public UninformedSampler<S> {
 public:
  using State = typename S::State;
  void score(std::span<const State> x, const State&, std::span<double> out) override {
    for (std::size_t i = 0; i < x.size(); ++i) out[i] = 0;
  }
  bool has_discriminator() const override { return false; }
};

// Defaults with learned stages so short that stage 3 does the work (a useless generator); the
// Tree one query at a time in batches of 8.
template <class S>
MpnetSettings short_learned_stages(SteerMode mode) {
  auto m = mpnet_defaults<S>(mode);
  if (mode == SteerMode::Path) {
    m.stage1_iterations = 20;
    m.stage2_iterations = 40;
  } else {
    m.batch = 8;
    m.threads = 1;
    m.stage1_iterations = 5;
    m.stage2_iterations = 10;
  }
  return m;
}

// The planner of `mode`.
template <class S>
PlanResult solve_mpnet(SteerMode mode, const World& w, const typename S::State& a,
                       const typename S::State& b, LearnedSampler<S>& g, const Termination& t,
                       const MpnetSettings& s) {
  return mode == SteerMode::Tree ? solve_mpnet_tree<S>(w, a, b, g, t, 1, s)
                                 : solve_mpnet_path<S>(w, a, b, g, t, 1, s);
}

// The query of the tests that compare a search with and without a step after its first solution
// (polishing, improvement): world 0, reachable problem 6, a goal-directed sampler whose "D" is
// the distance to the goal, short learned stages and goal connection.
template <class S>
struct AfterFirstSolution {
  World w = generate_world(S::kName, 0);
  std::pair<typename S::State, typename S::State> ab = reachable_problem<S>(w, 6);
  TowardsGoalSampler<S> g;
  Termination t = [] {
    Termination t;
    t.time_limit_s = 120;
    t.max_iterations = 50000;
    return t;
  }();

  static MpnetSettings settings(SteerMode mode) {
    auto m = short_learned_stages<S>(mode);
    m.goal_connect.radius = 2 * S::kGoalRadius;
    return m;
  }
  PlanResult solve(SteerMode mode, const MpnetSettings& s) {
    return solve_mpnet<S>(mode, w, ab.first, ab.second, g, t, s);
  }
  void expect_verified(const PlanResult& r, const char* name) const {
    expect_verified_plan<S>(w, ab.first, ab.second, r, name);
  }
};

}  // namespace

template <class S>
class MpnetTest : public ::testing::Test {};
TYPED_TEST_SUITE(MpnetTest, AllSystems, SystemNames);

// Every edge of a learned planner's plan says which stage made it, and the first solution's
// duration per stage adds up to its cost; a plan file keeps both. SST's edges are all search.
TYPED_TEST(MpnetTest, PlansRecordTheStageOfEveryEdge) {
  using S = TypeParam;
  AfterFirstSolution<S> q;
  for (const SteerMode mode : {SteerMode::Tree, SteerMode::Path}) {
    const PlanResult r = q.solve(mode, AfterFirstSolution<S>::settings(mode));
    ASSERT_TRUE(r.solved) << S::kName;
    ASSERT_FALSE(r.cost_history.empty());
    const auto& t = r.first_solution_stage_time;
    EXPECT_EQ(t[0], 0.0);
    EXPECT_NEAR(t[1] + t[2] + t[3], r.cost_history.front().cost, 1e-6) << S::kName;
    for (const PlanSegment& seg : r.segments)
      EXPECT_NE(seg.stage, SegmentStage::kUnknown) << S::kName;
    const Plan plan =
        make_plan(S::kName, q.w, "", std::vector<double>(q.ab.first.begin(), q.ab.first.end()),
                  std::vector<double>(q.ab.second.begin(), q.ab.second.end()), r, "mpnet", 1);
    const Plan back = plan_from_json(plan_to_json(plan, true), "test");
    ASSERT_EQ(back.segments.size(), r.segments.size());
    for (std::size_t k = 0; k < r.segments.size(); ++k)
      EXPECT_EQ(back.segments[k].stage, r.segments[k].stage);
    for (int k = 1; k < kSegmentStages; ++k)
      EXPECT_NEAR(back.stats.first_solution_stage_time[k], t[k], 1e-9);
  }
  Termination t;
  t.time_limit_s = 60;
  SstSettings goal_biased;
  goal_biased.goal_bias = 0.1;
  const PlanResult sst = solve_sst<S>(q.w, q.ab.first, q.ab.second, t, 1, goal_biased);
  ASSERT_TRUE(sst.solved);
  for (const PlanSegment& seg : sst.segments) EXPECT_EQ(seg.stage, SegmentStage::kSearch);
  EXPECT_NEAR(sst.first_solution_stage_time[3], sst.cost, 1e-6);
  EXPECT_EQ(learned_share(sst.first_solution_stage_time), 0.0);
}

// The -nolearn ablations: the same planners with UninformedSampler solve, verified, and its D
// is an estimate from the metric that no propagation beats (distance covered per second along
// random edges stays below metric_rate_bound).
TYPED_TEST(MpnetTest, UninformedSamplerPlansAndBoundsTheMetricsRate) {
  using S = TypeParam;
  const World w = generate_world(S::kName, 0);
  const auto [a, b] = reachable_problem<S>(w, 5);
  UninformedSampler<S> u;
  Termination t;
  t.time_limit_s = 60;
  t.max_iterations = 20000;
  expect_verified_plan<S>(w, a, b,
                          solve_mpnet_path<S>(w, a, b, u, t, 1, mpnet_defaults<S>(SteerMode::Path)),
                          "mpnet-path-nolearn");
  auto ts = mpnet_defaults<S>(SteerMode::Tree);
  ts.threads = 2;
  t.max_iterations = 4000;
  expect_verified_plan<S>(w, a, b, solve_mpnet_tree<S>(w, a, b, u, t, 1, ts), "mpnet-tree-nolearn");
  const double rate = metric_rate_bound<S>();
  ASSERT_TRUE(std::isfinite(rate) && rate > 0);
  Rng r(7);
  for (int k = 0; k < 200; ++k) {
    typename S::State x = S::sample_state(r), y = x;
    const auto c = sample_control<S>(r);
    const int steps = 1 + static_cast<int>(r.uniform_int(0, 50));
    for (int i = 0; i < steps; ++i) euler_step<S>(y, c, S::kDt);
    EXPECT_LE(S::distance(x, y), rate * steps * S::kDt * (1 + 1e-9)) << S::kName;
  }
  std::vector<typename S::State> from(8, a), out(8);
  u.sample(from, b, out, 3);
  for (const auto& x : out) EXPECT_TRUE(S::in_bounds(x));
  std::vector<double> h(8);
  u.score(from, b, h);
  EXPECT_DOUBLE_EQ(h[0], S::distance(a, b) / rate);
}

TYPED_TEST(MpnetTest, BothPlannersSolveWithAGoalDirectedSampler) {
  using S = TypeParam;
  const World w = generate_world(S::kName, 0);
  const auto [a, b] = reachable_problem<S>(w, 5);
  TowardsGoalSampler<S> g;
  Termination t;
  t.time_limit_s = 60;
  t.max_iterations = 20000;
  auto ps = mpnet_defaults<S>(SteerMode::Path);
  expect_verified_plan<S>(w, a, b, solve_mpnet_path<S>(w, a, b, g, t, 1, ps), "mpnet-path");
  auto nod = ps;
  nod.use_discriminator = false;
  expect_verified_plan<S>(w, a, b, solve_mpnet_path<S>(w, a, b, g, t, 1, nod), "mpnet-path-nod");
  auto ts = mpnet_defaults<S>(SteerMode::Tree);
  ts.batch = 16;
  ts.threads = 2;
  t.max_iterations = 2000;
  expect_verified_plan<S>(w, a, b, solve_mpnet_tree<S>(w, a, b, g, t, 1, ts), "mpnet-tree");
  // Learned edges ended where they enter the goal region.
  ps.steer_goal_check_steps = ts.steer_goal_check_steps = true;
  t.max_iterations = 20000;
  expect_verified_plan<S>(w, a, b, solve_mpnet_path<S>(w, a, b, g, t, 1, ps),
                          "mpnet-path, steer_goal_check_steps");
  t.max_iterations = 2000;
  expect_verified_plan<S>(w, a, b, solve_mpnet_tree<S>(w, a, b, g, t, 1, ts),
                          "mpnet-tree, steer_goal_check_steps");
}

TYPED_TEST(MpnetTest, StagewiseExplorationSolvesWhenTheGeneratorIsUseless) {
  using S = TypeParam;
  const World w = generate_world(S::kName, 0);
  const auto [a, b] = reachable_problem<S>(w, 6);
  UselessSampler<S> g;
  Termination t;
  t.time_limit_s = 120;
  t.max_iterations = 400000;
  const auto ps = short_learned_stages<S>(SteerMode::Path);
  expect_verified_plan<S>(w, a, b, solve_mpnet_path<S>(w, a, b, g, t, 1, ps), "mpnet-path");
  auto ts = short_learned_stages<S>(SteerMode::Tree);
  t.max_iterations = 50000;
  expect_verified_plan<S>(w, a, b, solve_mpnet_tree<S>(w, a, b, g, t, 1, ts), "mpnet-tree");
  // With the SST*-style radius schedule in stage 3 (the cart-pole Tree's default).
  ts.explore.shrink_every = 500;
  expect_verified_plan<S>(w, a, b, solve_mpnet_tree<S>(w, a, b, g, t, 1, ts),
                          "mpnet-tree, shrinking radii");
  // Learned iterations interleaved with stage 3 leave it complete.
  ts.explore.learned_every = 4;
  expect_verified_plan<S>(w, a, b, solve_mpnet_tree<S>(w, a, b, g, t, 1, ts),
                          "mpnet-tree, learned batches in stage 3");
  // So does a goal bias in stage 3's samples.
  ts.explore.learned_every = 0;
  ts.explore.sst.goal_bias = 0.1;
  expect_verified_plan<S>(w, a, b, solve_mpnet_tree<S>(w, a, b, g, t, 1, ts),
                          "mpnet-tree, goal-biased stage 3");
}

// A sampler with a controller: stage 1 rolls out its controls (controller_share of the steers,
// the rest CEM at G's targets); both planners solve, verified, with the rollouts' edges tagged
// as learned, whatever the thread count; share 0 plans exactly as a sampler without one.
TYPED_TEST(MpnetTest, ControllerRolloutsSolveAndShareZeroChangesNothing) {
  using S = TypeParam;
  const World w = generate_world(S::kName, 0);
  const auto [a, b] = reachable_problem<S>(w, 5);
  Termination t;
  t.time_limit_s = 60;
  t.max_iterations = 20000;
  for (const SteerMode mode : {SteerMode::Tree, SteerMode::Path}) {
    auto m = mpnet_defaults<S>(mode);
    m.goal_connect.radius = 2 * S::kGoalRadius;
    if (mode == SteerMode::Tree) m.batch = 16;
    t.max_iterations = mode == SteerMode::Tree ? 3000 : 20000;
    m.stage1_iterations = t.max_iterations;  // every iteration learned
    for (const double share : {1.0, 0.5}) {
      ControllerSampler<S> c;
      m.controller_share = share;
      m.threads = 1;
      const PlanResult r1 = solve_mpnet<S>(mode, w, a, b, c, t, m);
      expect_verified_plan<S>(w, a, b, r1, "controller rollouts");
      // (Half the steps may solve an easy problem before the first rollout.)
      if (share == 1.0) EXPECT_GT(c.calls, 0) << S::kName;
      ASSERT_TRUE(r1.solved) << S::kName << " share " << share;
      EXPECT_GT(learned_share(r1.first_solution_stage_time), 0.99) << S::kName;
      m.threads = 2;
      ControllerSampler<S> c2;
      const PlanResult r2 = solve_mpnet<S>(mode, w, a, b, c2, t, m);
      EXPECT_EQ(r1.iterations, r2.iterations) << S::kName;
      EXPECT_EQ(r1.cost, r2.cost) << S::kName;
      EXPECT_EQ(r1.tree_size, r2.tree_size) << S::kName;
    }
    // C towards G's targets instead of the goal.
    m.controller_share = 1;
    m.controller_to_generator = true;
    ControllerSampler<S> ct;
    expect_verified_plan<S>(w, a, b, solve_mpnet<S>(mode, w, a, b, ct, t, m),
                            "controller rollouts towards G's targets");
    EXPECT_GT(ct.towards, 0) << S::kName;
    m.controller_to_generator = false;
    m.controller_share = 0;
    m.threads = 1;
    t.max_iterations = mode == SteerMode::Tree ? 20 : 200;
    t.stop_at_first_solution = false;
    ControllerSampler<S> c;
    TowardsGoalSampler<S> g;
    const PlanResult with = solve_mpnet<S>(mode, w, a, b, c, t, m);
    const PlanResult without = solve_mpnet<S>(mode, w, a, b, g, t, m);
    EXPECT_EQ(c.calls, 0);
    EXPECT_EQ(with.iterations, without.iterations);
    EXPECT_EQ(with.tree_size, without.tree_size);
    EXPECT_EQ(with.cost, without.cost);
    t.stop_at_first_solution = true;
  }
}

// Stage 3 draws its edge durations from its own step range (explore_min_steps /
// explore_max_steps; the cart-pole's default is longer than SST's): with min = max every edge
// of a stage-3-only plan has that many steps, but the last, which ends at the goal region.
TYPED_TEST(MpnetTest, StageThreeEdgesKeepToTheirStepRange) {
  using S = TypeParam;
  const World w = generate_world(S::kName, 0);
  const auto [a, b] = reachable_problem<S>(w, 6, 6.0);  // far enough for several edges
  UselessSampler<S> g;
  Termination t;
  t.time_limit_s = 120;
  t.max_iterations = 50000;
  auto ts = short_learned_stages<S>(SteerMode::Tree);
  ts.stage1_iterations = ts.stage2_iterations = 0;
  ts.goal_connect.radius = 0;  // its goal-steered edges have durations of their own
  ts.polish.nodes = 0;
  const int steps = S::kSstMaxSteps / 2 + 1;  // one fixed duration, which the plan must show
  ts.explore.sst.min_steps = ts.explore.sst.max_steps = steps;
  const PlanResult r = solve_mpnet_tree<S>(w, a, b, g, t, 1, ts);
  expect_verified_plan<S>(w, a, b, r, "mpnet-tree, fixed stage-3 steps");
  ASSERT_GE(r.segments.size(), 2u);
  for (std::size_t k = 0; k < r.segments.size(); ++k) {
    const long n = std::lround(r.segments[k].duration / S::kDt);
    if (k + 1 < r.segments.size())
      EXPECT_EQ(n, steps) << "segment " << k;
    else
      EXPECT_LE(n, steps);
  }
}

// With explore_learned_every, stage 3 is the only stage left and the learned sampler still
// leads: a goal-directed generator solves from interleaved learned iterations alone.
TYPED_TEST(MpnetTest, LearnedIterationsInterleavedWithExplorationSolve) {
  using S = TypeParam;
  const World w = generate_world(S::kName, 0);
  const auto [a, b] = reachable_problem<S>(w, 5);
  TowardsGoalSampler<S> g;
  Termination t;
  // The iteration caps end these runs; the clock only guards against a hang, so that a loaded
  // machine cannot stop the two Tree runs at different iterations.
  t.time_limit_s = 600;
  t.max_iterations = 40000;
  auto ps = mpnet_defaults<S>(SteerMode::Path);
  ps.stage1_iterations = ps.stage2_iterations = 0;
  ps.explore.learned_every = 2;
  expect_verified_plan<S>(w, a, b, solve_mpnet_path<S>(w, a, b, g, t, 1, ps), "mpnet-path");
  auto ts = mpnet_defaults<S>(SteerMode::Tree);
  ts.stage1_iterations = ts.stage2_iterations = 0;
  ts.explore.learned_every = 2;
  ts.batch = 16;
  ts.threads = 2;
  t.max_iterations = 4000;
  const PlanResult r1 = solve_mpnet_tree<S>(w, a, b, g, t, 1, ts);
  expect_verified_plan<S>(w, a, b, r1, "mpnet-tree");
  // Deterministic in the seed, whatever the threads.
  ts.threads = 1;
  const PlanResult r2 = solve_mpnet_tree<S>(w, a, b, g, t, 1, ts);
  ASSERT_LT(r1.time_s, t.time_limit_s);
  ASSERT_LT(r2.time_s, t.time_limit_s);
  EXPECT_EQ(r1.iterations, r2.iterations);
  EXPECT_EQ(r1.tree_size, r2.tree_size);
  EXPECT_EQ(r1.segments.size(), r2.segments.size());
}

TEST(MpnetStages, LearnedIterationsInterleaveWithExploration) {
  using mpnet_detail::Stage;
  using mpnet_detail::stage_of;
  MpnetSettings s;
  s.stage1_iterations = 10;
  s.stage2_iterations = 20;
  EXPECT_EQ(stage_of(9, s), Stage::Cem);
  EXPECT_EQ(stage_of(10, s), Stage::Shooting);
  for (int it = 20; it < 200; ++it) EXPECT_EQ(stage_of(it, s), Stage::Explore) << it;
  s.explore.learned_every = 5;
  EXPECT_EQ(stage_of(10, s), Stage::Shooting);
  int learned = 0;
  for (int it = 20; it < 70; ++it) learned += stage_of(it, s) == Stage::Cem;
  EXPECT_EQ(learned, 10);
  EXPECT_EQ(stage_of(24, s), Stage::Cem);
  EXPECT_EQ(stage_of(25, s), Stage::Explore);
  EXPECT_EQ(stage_of(29, s), Stage::Cem);
  // Stage 2 shorter than stage 1 (no shooting): stage 3 starts after stage 1.
  s.stage2_iterations = 0;
  EXPECT_EQ(stage_of(10, s), Stage::Explore);
  EXPECT_EQ(stage_of(14, s), Stage::Cem);
}

// A stage 3 whose radii cover the whole state space never grows: every new state falls in the
// root's witness cell, and the root (cost 0) is cheaper. Shrinking the radii after a stretch of
// batches that added nothing (explore_shrink_stalled) lets the tree out, and it solves.
TYPED_TEST(MpnetTest, StalledExplorationShrinksItsRadiiAndSolves) {
  using S = TypeParam;
  const World w = generate_world(S::kName, 0);
  const auto [a, b] = reachable_problem<S>(w, 5);
  UselessSampler<S> g;
  Termination t;
  t.time_limit_s = 120;
  t.max_iterations = 3000;
  auto ts = short_learned_stages<S>(SteerMode::Tree);
  ts.delta_near = 1000;
  ts.delta_drain = 1000;
  ts.explore.shrink_every = 0;
  ts.explore.shrink_stalled = 0;
  const PlanResult stuck = solve_mpnet_tree<S>(w, a, b, g, t, 1, ts);
  EXPECT_FALSE(stuck.solved);
  EXPECT_EQ(stuck.tree_size, 1);
  EXPECT_EQ(stuck.iterations, t.max_iterations);
  ts.explore.shrink_stalled = 20;
  t.max_iterations = 50000;
  expect_verified_plan<S>(w, a, b, solve_mpnet_tree<S>(w, a, b, g, t, 1, ts),
                          "mpnet-tree, radii shrunk when stalled");
  auto ps = short_learned_stages<S>(SteerMode::Path);
  ps.delta_near = 1000;
  ps.delta_drain = 1000;
  ps.explore.shrink_every = 0;
  ps.explore.shrink_stalled = 20;
  ps.threads = 1;
  expect_verified_plan<S>(w, a, b, solve_mpnet_path<S>(w, a, b, g, t, 1, ps),
                          "mpnet-path, radii shrunk when stalled");
}

// A steered edge that passes through the goal region is cut at its first state there
// (steer_goal_check_steps); an edge that does not pass through it gives no cut.
TYPED_TEST(MpnetTest, EdgesThroughTheGoalRegionEndThere) {
  using S = TypeParam;
  using State = typename S::State;
  const World w = generate_world(S::kName, 0);
  const auto [a, b] = reachable_problem<S>(w, 3);
  (void)b;
  // A valid edge from a of segments of SST's longest duration, ending outside a's goal region
  // (the car needs several), and every state along it.
  Rng r(7);
  SteerEdge<S> e;
  std::vector<State> along;
  for (int tries = 0;; ++tries) {
    ASSERT_LT(tries, 10000) << "no valid edge found";
    e.segments.clear();
    along.clear();
    State x = a;
    bool ok = true;
    while (ok && e.segments.size() < 20 &&
           (along.empty() || S::distance(a, along.back()) <= S::kGoalRadius)) {
      SteerSegment<S> seg;
      seg.control = sample_control<S>(r);
      seg.steps = S::kSstMaxSteps;
      seg.duration = seg.steps * S::kDt;
      ok = propagate_visit<S>(x, seg.control, seg.steps, w,
                              [&](const State& y) { along.push_back(y); }) == seg.steps;
      seg.state = x;
      e.segments.push_back(seg);
    }
    if (ok && S::distance(a, along.back()) > S::kGoalRadius) break;
  }
  e.start = a;
  e.end_state = e.segments.back().state;
  e.valid = true;

  // The goal: the last state, so the first state within its region is the edge's new end.
  const State goal = along.back();
  std::size_t first = 0;
  while (S::distance(along[first], goal) > S::kGoalRadius) ++first;
  SteerEdge<S> cut;
  ASSERT_TRUE(mpnet_detail::end_edge_at_goal<S>(e, goal, w, cut));
  int steps = 0;
  State x = a;
  for (const auto& seg : cut.segments) {
    EXPECT_EQ(propagate<S>(x, seg.control, seg.steps, w), seg.steps);
    EXPECT_EQ(x, seg.state);
    EXPECT_DOUBLE_EQ(seg.duration, seg.steps * S::kDt);
    steps += seg.steps;
  }
  EXPECT_EQ(x, cut.end_state);
  EXPECT_EQ(static_cast<std::size_t>(steps), first + 1);
  EXPECT_EQ(cut.end_state, along[first]);
  EXPECT_LE(S::distance(cut.end_state, goal), S::kGoalRadius);

  // A goal no state of the edge comes near: no cut.
  int tries = 0;
  State far{};
  for (bool near = true; near;) {
    ASSERT_LT(++tries, 10000) << "no far goal found";
    far = S::sample_state(r);
    near = false;
    for (const State& y : along) near = near || S::distance(y, far) <= S::kGoalRadius;
  }
  SteerEdge<S> untouched;
  EXPECT_FALSE(mpnet_detail::end_edge_at_goal<S>(e, far, w, untouched));
  EXPECT_TRUE(untouched.segments.empty());
}

// Greedy parents: the first greedy_parents pairs of every learned batch start from the active
// node nearest the goal, so no other parent of the batch is nearer; the plan still verifies.
TYPED_TEST(MpnetTest, TreeGreedyParentsAreTheNodeNearestTheGoal) {
  using S = TypeParam;
  using State = typename S::State;
  struct Recording : TowardsGoalSampler<S> {
    int batches = 0, violations = 0;
    void sample(std::span<const State> x, const State& goal, std::span<State> out,
                std::uint64_t seed) override {
      ++batches;
      for (std::size_t i = 1; i < x.size(); ++i) {
        if (i < 2 && x[i] != x[0]) ++violations;  // both greedy slots: the same node
        if (S::distance(x[i], goal) < S::distance(x[0], goal) - 1e-9) ++violations;
      }
      TowardsGoalSampler<S>::sample(x, goal, out, seed);
    }
  };
  const World w = generate_world(S::kName, 0);
  const auto [a, b] = reachable_problem<S>(w, 5);
  Recording g;
  Termination t;
  t.time_limit_s = 60;
  t.max_iterations = 2000;
  auto ts = mpnet_defaults<S>(SteerMode::Tree);
  ts.batch = 6;
  ts.greedy_parents = 2;
  ts.threads = 1;
  expect_verified_plan<S>(w, a, b, solve_mpnet_tree<S>(w, a, b, g, t, 1, ts), "mpnet-tree");
  EXPECT_GT(g.batches, 0);
  EXPECT_EQ(g.violations, 0);
}

// goal_bias_nearest: goal-biased Tree pairs start from the node nearest the goal. With every
// pair goal-biased and a useless generator, the learned stage alone (no stage 3) descends from
// the tree's front towards a goal 1.5 goal radii away and solves, except on the acrobot, whose
// swing-up needs motions away from the goal first; with stage 3 after it, every system solves.
// The plans verify.
TYPED_TEST(MpnetTest, TreeGoalBiasedPairsFromTheNodeNearestTheGoalSolve) {
  using S = TypeParam;
  const World w = generate_world(S::kName, 0);
  const auto [a, b] = reachable_problem<S>(w, 5, 1.5);
  UselessSampler<S> g;
  Termination t;
  t.time_limit_s = 60;
  t.max_iterations = 3000;
  auto ts = mpnet_defaults<S>(SteerMode::Tree);
  ts.batch = 4;
  ts.threads = 1;
  ts.goal_bias = 1.0;
  ts.goal_bias_nearest = true;
  ts.goal_connect.radius = 0;  // the goal-biased pairs alone, not goal connection
  if constexpr (!std::is_same_v<S, Acrobot>) {
    auto cem_only = ts;
    cem_only.stage1_iterations = cem_only.stage2_iterations = t.max_iterations;
    expect_verified_plan<S>(w, a, b, solve_mpnet_tree<S>(w, a, b, g, t, 1, cem_only),
                            "mpnet-tree, goal_bias_nearest, CEM only");
  }
  ts.stage1_iterations = 50;
  ts.stage2_iterations = 100;
  t.max_iterations = 0;
  expect_verified_plan<S>(w, a, b, solve_mpnet_tree<S>(w, a, b, g, t, 1, ts),
                          "mpnet-tree, goal_bias_nearest");
}

// Goal connection steers every node added near the goal at the goal region: with a useless
// generator and no goal bias, the learned stage alone then solves a near goal (the root is
// queued too). The acrobot's swing-up must first move away from the goal, so it gets stage 3.
TYPED_TEST(MpnetTest, GoalConnectionSolvesFromNodesNearTheGoal) {
  using S = TypeParam;
  const World w = generate_world(S::kName, 0);
  const auto [a, b] = reachable_problem<S>(w, 5, 1.5);
  UselessSampler<S> g;
  Termination t;
  t.time_limit_s = 60;
  t.max_iterations = 3000;
  for (const SteerMode mode : {SteerMode::Tree, SteerMode::Path}) {
    auto m = mpnet_defaults<S>(mode);
    m.batch = 4;
    m.threads = 1;
    m.goal_bias = 0;
    m.goal_connect.radius = 1e9;
    if constexpr (std::is_same_v<S, Acrobot>) {
      m.stage1_iterations = 20;
      m.stage2_iterations = 40;
      t.max_iterations = 0;
    } else {
      m.stage1_iterations = m.stage2_iterations = t.max_iterations;
    }
    const PlanResult r = solve_mpnet<S>(mode, w, a, b, g, t, m);
    expect_verified_plan<S>(w, a, b, r, steer_mode_name(mode));
  }
}

// Polishing runs after the search has found its first solution: the same search, then a plan
// at most as dear, which verifies; the first solution's time is when polishing ended.
TYPED_TEST(MpnetTest, PolishingKeepsTheSearchAndNeverRaisesTheCost) {
  AfterFirstSolution<TypeParam> q;
  for (const SteerMode mode : {SteerMode::Tree, SteerMode::Path}) {
    auto m = q.settings(mode);
    auto solve = [&](const MpnetSettings& s) { return q.solve(mode, s); };
    const PlanResult plain = solve(m);
    m.polish.nodes = 64;
    const PlanResult polished = solve(m);
    const char* name = steer_mode_name(mode);
    q.expect_verified(plain, name);
    q.expect_verified(polished, name);
    EXPECT_EQ(plain.iterations, polished.iterations) << name;
    EXPECT_LE(polished.cost, plain.cost) << name;
    EXPECT_GE(polished.first_solution_time_s, polished.cost_history.back().time_s) << name;
    // Without the discriminator (MP-Path: one generator sample, another search) the
    // candidates are the nearest to the goal, with the same guarantees.
    m.use_discriminator = false;
    m.polish.nodes = 0;
    const PlanResult plain_nod = solve(m);
    m.polish.nodes = 64;
    const PlanResult nearest = solve(m);
    q.expect_verified(nearest, name);
    EXPECT_EQ(plain_nod.iterations, nearest.iterations) << name;
    EXPECT_LE(nearest.cost, plain_nod.cost) << name;
  }
}

// Improvement (improve_ratio) goes on from the first solution: the same first solution, then a
// plan at most as dear, which verifies, returned when the improvement ended. A ratio every
// solution meets, or no discriminator, changes nothing.
TYPED_TEST(MpnetTest, ImprovementGoesOnFromTheFirstSolutionAndNeverRaisesTheCost) {
  AfterFirstSolution<TypeParam> q;  // its "D" is the distance: every cost exceeds 1e-9 × it
  for (const SteerMode mode : {SteerMode::Tree, SteerMode::Path}) {
    auto m = q.settings(mode);
    m.polish.nodes = 0;
    auto solve = [&](const MpnetSettings& s) { return q.solve(mode, s); };
    const char* name = steer_mode_name(mode);
    const PlanResult plain = solve(m);
    ASSERT_TRUE(plain.solved) << name;
    m.improve.ratio = 1e-9;
    m.improve.iterations = 300;
    const PlanResult improved = solve(m);
    q.expect_verified(improved, name);
    ASSERT_FALSE(improved.cost_history.empty()) << name;
    EXPECT_EQ(improved.cost_history.front().cost, plain.cost) << name;
    EXPECT_EQ(improved.cost_history.front().iteration, plain.cost_history.front().iteration)
        << name;
    EXPECT_LE(improved.cost, plain.cost) << name;
    EXPECT_GT(improved.iterations, plain.iterations) << name;
    EXPECT_GE(improved.first_solution_time_s, improved.cost_history.back().time_s) << name;
    // No solution meets the ratio, so the improvement ran all its iterations.
    // (Plus one when the first solution came from goal connection, before its iteration's count.)
    EXPECT_GE(improved.iterations, plain.iterations + m.improve.iterations) << name;
    EXPECT_LE(improved.iterations, plain.iterations + m.improve.iterations + 1) << name;
    m.improve.ratio = 1e9;
    const PlanResult met = solve(m);
    EXPECT_EQ(met.iterations, plain.iterations) << name;
    EXPECT_EQ(met.cost, plain.cost) << name;
    m.improve.ratio = 1e-9;
    m.use_discriminator = false;
    const PlanResult nod_improve = solve(m);
    m.improve.ratio = 0;
    const PlanResult nod = solve(m);
    EXPECT_EQ(nod_improve.iterations, nod.iterations) << name;
    EXPECT_EQ(nod_improve.cost, nod.cost) << name;
  }
}

// Both planners steer on their threads (Tree: the pairs of a batch; Path: the rollouts of its
// steer): the same run with 1 and 2 threads gives the same tree and plan.
TYPED_TEST(MpnetTest, ResultsDoNotDependOnThreadCount) {
  using S = TypeParam;
  const World w = generate_world(S::kName, 1);
  const auto [a, b] = reachable_problem<S>(w, 9);
  TowardsGoalSampler<S> g;
  Termination t;
  t.time_limit_s = 60;
  t.stop_at_first_solution = false;
  auto expect_same = [&](const char* planner, auto solve, MpnetSettings s) {
    s.threads = 1;
    const PlanResult r1 = solve(s);
    s.threads = 2;
    const PlanResult r2 = solve(s);
    EXPECT_EQ(r1.iterations, r2.iterations) << planner;
    EXPECT_EQ(r1.tree_size, r2.tree_size) << planner;
    EXPECT_EQ(r1.solved, r2.solved) << planner;
    EXPECT_EQ(r1.cost, r2.cost) << planner;
    EXPECT_GT(r1.tree_size, 1) << planner;
  };
  t.max_iterations = 6;
  auto tree = mpnet_defaults<S>(SteerMode::Tree);
  tree.batch = 12;
  expect_same(
      "mpnet-tree",
      [&](const MpnetSettings& s) { return solve_mpnet_tree<S>(w, a, b, g, t, 3, s); }, tree);
  tree.goal_connect.radius = 3 * S::kGoalRadius;
  expect_same(
      "mpnet-tree, goal connection",
      [&](const MpnetSettings& s) { return solve_mpnet_tree<S>(w, a, b, g, t, 3, s); }, tree);
  t.max_iterations = 150;
  auto path = mpnet_defaults<S>(SteerMode::Path);
  expect_same(
      "mpnet-path",
      [&](const MpnetSettings& s) { return solve_mpnet_path<S>(w, a, b, g, t, 3, s); }, path);
  path.goal_connect.radius = 3 * S::kGoalRadius;
  expect_same(
      "mpnet-path, goal connection",
      [&](const MpnetSettings& s) { return solve_mpnet_path<S>(w, a, b, g, t, 3, s); }, path);
}

// Tuning is data: each system's preset loads, gives every value a reason, and its settings are
// the mechanism defaults with exactly the preset's keys changed.
TYPED_TEST(MpnetTest, PresetsAreTheMechanismDefaultsPlusTheirListedKeys) {
  using S = TypeParam;
  const Json& p = planner_preset(S::kName);
  ASSERT_TRUE(p.is_object());
  EXPECT_EQ(p.value("system", std::string()), S::kName);
  for (const SteerMode mode : {SteerMode::Tree, SteerMode::Path}) {
    const Json params = preset_params(S::kName, mode);
    const MpnetSettings base = mpnet_mechanism_defaults<S>(mode);
    MpnetSettings again = base;
    ParamReader r(params);
    read_mpnet_params<S>(r, again);
    const MpnetSettings tuned = mpnet_defaults<S>(mode);
    EXPECT_EQ(tuned.cem.n_sample, again.cem.n_sample);
    EXPECT_EQ(tuned.batch, again.batch);
    EXPECT_EQ(tuned.delta_near, again.delta_near);
    EXPECT_EQ(tuned.cem.weights, again.cem.weights);
    EXPECT_EQ(tuned.cem.loss, again.cem.loss);
    // A key the preset does not list keeps its mechanism default.
    if (!params.contains("stage1_iterations"))
      EXPECT_EQ(tuned.stage1_iterations, base.stage1_iterations);
    if (!params.contains("n_sample")) EXPECT_EQ(tuned.cem.n_sample, base.cem.n_sample);
    EXPECT_NO_THROW(validate_cem_settings(tuned.cem, S::kStateDim, S::kControlDim, "preset"));
  }
}

TEST(Presets, LayoutIsChecked) {
  EXPECT_NO_THROW(
      parse_preset("car", R"({"system": "car", "tree": {"batch": {"value": 4, "why": "x"}}})"));
  const auto error = [](const std::string& text) {
    try {
      parse_preset("car", text);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error(R"({"system": "cartpole"})").find("\"system\" must be \"car\""),
            std::string::npos);
  EXPECT_NE(error(R"({"system": "car", "tree": {"batch": {"value": 4}}})").find("tree.batch"),
            std::string::npos);
  EXPECT_NE(error(R"({"system": "car", "tree": {"batch": {"value": 4, "why": ""}}})").find("why"),
            std::string::npos);
  EXPECT_NE(error(R"({"system": "car", "fast": {}})").find("unknown section"), std::string::npos);
  EXPECT_TRUE(planner_preset("boat").empty());
}
