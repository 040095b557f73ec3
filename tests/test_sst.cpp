// Nearest neighbours equal brute force under every system's metric; the SST tree keeps its
// witness invariants; SST solves small problems for every system and its plans verify.
#include <gtest/gtest.h>

#include <set>

#include "mpcmpnet/plan/verify.hpp"
#include "mpcmpnet/planners/sst.hpp"
#include "mpcmpnet/problems/problems.hpp"
#include "mpcmpnet/world/generate.hpp"
#include "planning_fixture.hpp"
#include "systems_fixture.hpp"

using namespace mpcmpnet;

template <class S>
class SstTest : public ::testing::Test {};
TYPED_TEST_SUITE(SstTest, AllSystems, SystemNames);

TYPED_TEST(SstTest, EmbeddingIsALowerBoundOfTheMetric) {
  using S = TypeParam;
  Rng r(21);
  for (int i = 0; i < 2000; ++i) {
    const auto a = S::sample_state(r), b = S::sample_state(r);
    double ea[S::kEmbedDim], eb[S::kEmbedDim];
    S::embed(a, ea);
    S::embed(b, eb);
    double d2 = 0;
    for (int k = 0; k < S::kEmbedDim; ++k) d2 += (ea[k] - eb[k]) * (ea[k] - eb[k]);
    EXPECT_LE(std::sqrt(d2), S::distance(a, b) + 1e-9);
  }
}

// The nearest live id by a linear scan (ties: smallest id).
template <class S>
int brute_force_nearest(const typename S::State& x, const std::vector<typename S::State>& pts,
                        const std::set<int>& live, double* distance = nullptr) {
  int best = -1;
  double best_d = 1e300;
  for (int id : live) {
    const double d = S::distance(x, pts[id]);
    if (d < best_d || (d == best_d && id < best)) best_d = d, best = id;
  }
  if (distance) *distance = best_d;
  return best;
}

TYPED_TEST(SstTest, NearestNeighboursEqualBruteForce) {
  using S = TypeParam;
  Rng r(5);
  NearestNeighbors<S> nn;
  std::vector<typename S::State> pts;
  std::set<int> live;
  for (int i = 0; i < 3000; ++i) {
    // Clustered data (half near a few centres) exercises the candidate filtering.
    auto x = S::sample_state(r);
    if (i % 2 && !pts.empty()) {
      x = pts[r.uniform_int(0, static_cast<std::int64_t>(pts.size()) - 1)];
      x[0] += r.uniform(-0.05, 0.05);
      S::project(x);
    }
    pts.push_back(x);
    nn.insert(i, x);
    live.insert(i);
    if (i % 3 == 0 && i > 10) {  // remove about a third (compaction: the test below)
      const int victim = static_cast<int>(r.uniform_int(0, i));
      nn.remove(victim);
      live.erase(victim);
    }
  }
  ASSERT_EQ(nn.size(), live.size());
  for (int q = 0; q < 200; ++q) {
    const auto x = S::sample_state(r);
    double best_d = 0;
    const int best = brute_force_nearest<S>(x, pts, live, &best_d);
    double got_d = 0;
    const int got = nn.nearest(x, &got_d);
    EXPECT_EQ(got, best);
    EXPECT_NEAR(got_d, best_d, 1e-12);
    // Radius query around a stored point with a radius that catches a handful.
    const double radius = 0.5 * (S::distance(x, pts[best]) + 1.0);
    std::set<int> expected, found;
    for (int id : live)
      if (S::distance(x, pts[id]) <= radius) expected.insert(id);
    nn.within(x, radius, [&](int id, double d) {
      EXPECT_TRUE(found.insert(id).second) << "visited twice: " << id;
      EXPECT_NEAR(d, S::distance(x, pts[id]), 1e-12);
    });
    EXPECT_EQ(found, expected);
    // The bounded nearest: the nearest when it is within the bound, else none.
    // (1 + 1e-12): an index whose embedding is the metric (acrobot) agrees up to rounding.
    for (const double bound : {0.5 * best_d, best_d * (1 + 1e-12), 2.0 * best_d + 0.1}) {
      double bd = 0;
      const int b = nn.nearest_within(x, bound, &bd);
      if (best_d <= bound) {
        EXPECT_EQ(b, best);
        EXPECT_NEAR(bd, best_d, 1e-12);
      } else {
        EXPECT_EQ(b, -1);
      }
    }
    // BestNear in one traversal = least key within the radius, else the nearest. The key makes
    // ties likely (ids in the same decade share it), which exercises the tie rule.
    const auto key = [](int id) { return static_cast<double>(id / 10); };
    for (const double rad : {0.5 * best_d, radius}) {
      int want = -1;
      double want_key = 1e300;
      for (int id : live)
        if (S::distance(x, pts[id]) <= rad &&
            (key(id) < want_key || (key(id) == want_key && id < want)))
          want_key = key(id), want = id;
      if (want < 0) want = best;
      EXPECT_EQ(nn.least_key_within_or_nearest(x, rad, key), want);
    }
  }
}

// The index reorders its slots (leaf order, merges, compaction): ids must keep their states,
// and queries must stay exact after most points are removed and the set regrows.
TYPED_TEST(SstTest, NearestNeighboursStayExactThroughCompactionAndRegrowth) {
  using S = TypeParam;
  Rng r(11);
  NearestNeighbors<S> nn;
  std::vector<typename S::State> pts;
  std::set<int> live;
  const auto check = [&] {
    ASSERT_EQ(nn.size(), live.size());
    for (int id : live) ASSERT_EQ(nn.state_of(id), pts[id]) << "id " << id;
    for (int q = 0; q < 50; ++q) {
      const auto x = S::sample_state(r);
      ASSERT_EQ(nn.nearest(x), brute_force_nearest<S>(x, pts, live));
    }
  };
  for (int i = 0; i < 2000; ++i) {
    pts.push_back(S::sample_state(r));
    nn.insert(i, pts.back());
    live.insert(i);
  }
  check();
  for (int i = 0; i < 2000; ++i)  // three quarters removed: the dead outnumber the live
    if (i % 4 != 0) {
      nn.remove(i);
      live.erase(i);
    }
  check();
  for (int i = 2000; i < 3500; ++i) {
    pts.push_back(S::sample_state(r));
    nn.insert(i, pts.back());
    live.insert(i);
  }
  check();
}

// A bounded nearest query answered before a few insertions, then brought up to date with
// nearest_within_update, equals the query asked after them — including ties, which the
// duplicated states below make certain (the older id must win, as in a fresh query).
TYPED_TEST(SstTest, NearestWithinUpdatedAfterInsertionsEqualsAFreshQuery) {
  using S = TypeParam;
  Rng r(17);
  NearestNeighbors<S> nn;
  std::vector<typename S::State> pts;
  int next_id = 0;
  const auto add = [&](const typename S::State& x) {
    pts.push_back(x);
    nn.insert(next_id++, x);
  };
  for (int i = 0; i < 1500; ++i) add(S::sample_state(r));
  for (int round = 0; round < 200; ++round) {
    const auto x = S::sample_state(r);
    double d_before = 0;
    nn.nearest(x, &d_before);
    const double radius = round % 4 == 0 ? 0.5 * d_before : 1.5 * d_before;
    double before_d = 0;
    const int before = nn.nearest_within(x, radius, &before_d);
    const int first_new = next_id;
    for (int k = 0; k < 1 + round % 8; ++k) {
      // New points next to x, one an exact copy of an existing point, and some in the
      // buffer's absorption (the index rebuilds a level every 32 insertions).
      auto y = S::sample_state(r);
      if (k % 3 == 0) y = pts[r.uniform_int(0, static_cast<std::int64_t>(pts.size()) - 1)];
      if (k % 3 == 1) {
        y = x;
        y[0] += r.uniform(-0.3, 0.3) * d_before;
        S::project(y);
      }
      add(y);
    }
    double fresh_d = 0, updated_d = 0;
    const int fresh = nn.nearest_within(x, radius, &fresh_d);
    const int updated =
        nn.nearest_within_update(x, radius, before, before_d, first_new, &updated_d);
    ASSERT_EQ(updated, fresh) << "round " << round;
    EXPECT_EQ(updated_d, fresh_d) << "round " << round;
  }
}

// q and −q are one rotation: a stored state is found from a query with the opposite sign, at
// distance 0, and radius queries see it once.
TEST(NearestNeighborsQuadrotor, FindsTheSameRotationWithTheOppositeQuaternionSign) {
  Rng r(9);
  NearestNeighbors<Quadrotor> nn;
  std::vector<Quadrotor::State> pts;
  for (int i = 0; i < 500; ++i) {
    pts.push_back(Quadrotor::sample_state(r));
    nn.insert(i, pts.back());
  }
  for (int i : {0, 17, 250, 499}) {
    auto x = pts[i];
    for (int k = 3; k < 7; ++k) x[k] = -x[k];
    double d = 1;
    EXPECT_EQ(nn.nearest(x, &d), i);
    EXPECT_EQ(d, 0.0);
    int seen = 0;
    nn.within(x, 1e-6, [&](int id, double) { seen += id == i; });
    EXPECT_EQ(seen, 1);
  }
}

template <class S>
PlanResult expect_sst_solves(const World& w, std::uint64_t problem_seed, std::int64_t iterations,
                             const SstSettings& s = {}) {
  const auto [start, goal] = reachable_problem<S>(w, problem_seed, 2.5);
  Termination t;
  t.time_limit_s = 120;
  t.max_iterations = iterations;
  PlanResult res = solve_sst<S>(w, start, goal, t, 1, s);
  expect_verified_plan<S>(w, start, goal, res, "sst");
  return res;
}

TYPED_TEST(SstTest, SolvesAnObstacleFreeProblemAndThePlanVerifies) {
  using S = TypeParam;
  expect_sst_solves<S>(empty_world<S>(), 3, 300000);
}

TYPED_TEST(SstTest, SolvesAClutteredProblemAndThePlanVerifies) {
  using S = TypeParam;
  expect_sst_solves<S>(generate_world(S::kName, 0), 4, 300000);
}

// Termination::return_tree: the tree SST returns has every live node once, parents before
// children, the root at the start, and every edge replays bit-exactly from its parent's state to
// the node's. The plan file carries it through a round trip.
TYPED_TEST(SstTest, ReturnsItsSearchTreeAndThePlanFileKeepsIt) {
  using S = TypeParam;
  const World w = generate_world(S::kName, 0);
  const auto [start, goal] = reachable_problem<S>(w, 5, 2.5);
  Termination t;
  t.time_limit_s = 120;
  t.max_iterations = 3000;
  t.stop_at_first_solution = false;
  t.return_tree = true;
  const PlanResult res = solve_sst<S>(w, start, goal, t, 2);
  ASSERT_TRUE(res.tree.has_value());
  const PlanTree& tree = *res.tree;
  ASSERT_EQ(static_cast<std::int64_t>(tree.nodes.size()), res.tree_size);
  EXPECT_EQ(tree.nodes[0].parent, -1);
  EXPECT_EQ(tree.nodes[0].state, std::vector<double>(start.begin(), start.end()));
  for (std::size_t i = 1; i < tree.nodes.size(); ++i) {
    const PlanTreeNode& n = tree.nodes[i];
    ASSERT_GE(n.parent, 0);
    ASSERT_LT(n.parent, static_cast<int>(i));
    const PlanTreeNode& parent = tree.nodes[n.parent];
    typename S::State x;
    for (int k = 0; k < S::kStateDim; ++k) x[k] = parent.state[k];
    double cost = parent.cost;
    ASSERT_FALSE(n.edge.empty());
    for (const PlanSegment& seg : n.edge) {
      typename S::Control u;
      for (int k = 0; k < S::kControlDim; ++k) u[k] = seg.control[k];
      const int steps = static_cast<int>(std::llround(seg.duration / S::kDt));
      ASSERT_EQ(propagate<S>(x, u, steps, w), steps);
      cost += seg.duration;
    }
    EXPECT_EQ(std::vector<double>(x.begin(), x.end()), n.state) << "node " << i;
    EXPECT_NEAR(cost, n.cost, 1e-9);
  }
  const Plan plan = make_plan(S::kName, w, "", std::vector<double>(start.begin(), start.end()),
                              std::vector<double>(goal.begin(), goal.end()), res, "sst", 2);
  const Plan back = plan_from_json(plan_to_json(plan, true), "tree.json");
  ASSERT_TRUE(back.tree.has_value());
  ASSERT_EQ(back.tree->nodes.size(), tree.nodes.size());
  for (std::size_t i = 0; i < tree.nodes.size(); ++i) {
    EXPECT_EQ(back.tree->nodes[i].parent, tree.nodes[i].parent);
    EXPECT_EQ(back.tree->nodes[i].state, tree.nodes[i].state);
    EXPECT_EQ(back.tree->nodes[i].edge.size(), tree.nodes[i].edge.size());
  }
  // Stopped at its first solution, the solution's end is a node of the tree (an anytime run
  // may prune it once a cheaper node displaces it).
  t.stop_at_first_solution = true;
  t.max_iterations = 300000;
  const PlanResult first = solve_sst<S>(w, start, goal, t, 2);
  ASSERT_TRUE(first.solved && first.tree.has_value());
  bool found = false;
  for (const PlanTreeNode& n : first.tree->nodes)
    found = found || n.state == first.segments.back().state;
  EXPECT_TRUE(found);
  // Without the request there is no tree.
  t.return_tree = false;
  EXPECT_FALSE(solve_sst<S>(w, start, goal, t, 2).tree.has_value());
}

TEST(Sst, SolvesStandardAcrobotProblems) {
  const World w = generate_world("acrobot", 0);
  for (const Problem& p : generate_problems(w, 3, 1)) {
    Acrobot::State a, b;
    for (int i = 0; i < 4; ++i) a[i] = p.start[i], b[i] = p.goal[i];
    Termination t;
    t.time_limit_s = 60;
    t.max_iterations = 300000;
    const PlanResult res = solve_sst<Acrobot>(w, a, b, t, 7);
    ASSERT_TRUE(res.solved) << "problem " << p.id;
    const Plan plan =
        make_plan("acrobot", w, "", p.start, p.goal, 2.0, Acrobot::kDt, res, "sst", 7);
    EXPECT_TRUE(verify_plan(plan).valid) << verify_plan(plan).message;
  }
}

namespace {

// Problem 0 of an acrobot world (the standard start, a generated goal).
struct AcrobotQuery {
  World world;
  Problem problem;
  Acrobot::State start{0, 0, 0, 0}, goal{};
};
AcrobotQuery first_acrobot_problem(int world_id) {
  AcrobotQuery q{generate_world("acrobot", world_id), {}};
  q.problem = generate_problems(q.world, 1, 1)[0];
  for (int i = 0; i < 4; ++i) q.goal[i] = q.problem.goal[i];
  return q;
}

}  // namespace

TEST(Sst, SameSeedSameResult) {
  const AcrobotQuery q = first_acrobot_problem(1);
  const World& w = q.world;
  const Acrobot::State &a = q.start, &b = q.goal;
  Termination t;
  t.max_iterations = 20000;
  t.stop_at_first_solution = false;
  t.time_limit_s = 60;
  const auto r1 = solve_sst<Acrobot>(w, a, b, t, 11), r2 = solve_sst<Acrobot>(w, a, b, t, 11);
  EXPECT_EQ(r1.solved, r2.solved);
  EXPECT_EQ(r1.cost, r2.cost);
  EXPECT_EQ(r1.tree_size, r2.tree_size);
  ASSERT_EQ(r1.segments.size(), r2.segments.size());
  for (std::size_t i = 0; i < r1.segments.size(); ++i)
    EXPECT_EQ(r1.segments[i].state, r2.segments[i].state);
  const auto r3 = solve_sst<Acrobot>(w, a, b, t, 12);
  EXPECT_NE(r1.tree_size, r3.tree_size);
}

TEST(Sst, AnytimeCostNeverIncreasesAndIterationBudgetIsExact) {
  const AcrobotQuery q = first_acrobot_problem(2);
  const World& w = q.world;
  const Acrobot::State &a = q.start, &b = q.goal;
  Termination t;
  t.max_iterations = 60000;
  t.stop_at_first_solution = false;
  t.time_limit_s = 60;
  const auto r = solve_sst<Acrobot>(w, a, b, t, 3);
  EXPECT_EQ(r.iterations, 60000);
  for (std::size_t i = 1; i < r.cost_history.size(); ++i)
    EXPECT_LT(r.cost_history[i].cost, r.cost_history[i - 1].cost);
  if (r.solved) {
    EXPECT_EQ(r.cost, r.cost_history.back().cost);
    EXPECT_EQ(r.first_solution_time_s, r.cost_history.front().time_s);
  }
}

namespace {

// SST's loop on a bare tree: random state → BestNear → random control and duration → witness
// competition. Counts the valid edges the tree took and those it rejected.
struct GrowthCounts {
  int added = 0, rejected = 0;
};
GrowthCounts grow_acrobot_tree(SstTree<Acrobot>& tree, const World& w, int iterations,
                               std::uint64_t seed) {
  using S = Acrobot;
  Rng r(seed);
  EdgeSegment<S> e;
  GrowthCounts counts;
  for (int it = 0; it < iterations; ++it) {
    const int parent = tree.best_near(S::sample_state(r));
    e.control = sample_control<S>(r);
    e.steps = static_cast<int>(r.uniform_int(5, 100));
    auto x = tree.node(parent).x;
    if (propagate<S>(x, e.control, e.steps, w) < e.steps) continue;
    e.end = x;
    const double cost = tree.node(parent).cost + e.steps * S::kDt;
    ++(tree.add_if_better(parent, x, cost, std::span(&e, 1)) >= 0 ? counts.added : counts.rejected);
  }
  return counts;
}

// Each witness has at most one representative, representatives are active, and every active
// node represents exactly one witness (the root represents witness 0).
void expect_one_witness_per_active_node(const SstTree<Acrobot>& tree) {
  std::set<int> reps;
  for (std::size_t wi = 0; wi < tree.witness_count(); ++wi) {
    const int rep = tree.witness_representative(static_cast<int>(wi));
    if (rep < 0) continue;
    EXPECT_TRUE(reps.insert(rep).second) << "node represents two witnesses";
    EXPECT_TRUE(tree.node(rep).active);
  }
  EXPECT_EQ(reps.size(), tree.active_count());
}

}  // namespace

TEST(SstTree, WitnessInvariantsHoldWhileGrowing) {
  // After every insertion: each witness has at most one representative, representatives are
  // active, every active node lies within δ_drain of its witness, alive nodes' parents are
  // alive, and inactive leaves never survive (pruning).
  using S = Acrobot;
  const World w = generate_world("acrobot", 0);
  SstTree<S> tree(S::kSstDeltaNear, S::kSstDeltaDrain, S::kDt);
  tree.reset({0, 0, 0, 0});
  const GrowthCounts grown = grow_acrobot_tree(tree, w, 20000, 9);
  ASSERT_GT(grown.added, 100);
  std::size_t alive = 0, active = 0;
  std::vector<int> children(tree.created_count(), 0);
  for (std::size_t id = 0; id < tree.created_count(); ++id) {
    const auto& n = tree.node(static_cast<int>(id));
    if (!n.alive) continue;
    ++alive;
    if (n.active) ++active;
    if (id > 0) {
      EXPECT_TRUE(tree.node(n.parent).alive);
      ++children[n.parent];
      double along_path = 0;  // cost-from-root is the duration of the edges that lead here
      for (const auto& seg : tree.path_to(static_cast<int>(id))) along_path += seg.steps * S::kDt;
      EXPECT_NEAR(n.cost, along_path, 1e-9);
      EXPECT_GT(n.cost, tree.node(n.parent).cost);
    }
  }
  for (std::size_t id = 1; id < tree.created_count(); ++id) {
    const auto& n = tree.node(static_cast<int>(id));
    if (!n.alive) continue;
    EXPECT_EQ(children[id], n.children);
    if (!n.active) {
      EXPECT_GT(n.children, 0) << "inactive leaf " << id << " was not pruned";
    }
  }
  EXPECT_EQ(alive, tree.alive_count());
  EXPECT_EQ(active, tree.active_count());
  expect_one_witness_per_active_node(tree);
}

TEST(SstTree, WithoutPruningEveryDisplacedRepresentativeStaysActive) {
  // prune_displaced = false (OMPL 1.5's control::SST): the witness competition still rejects
  // states that are not cheaper, but a displaced representative stays active and alive.
  using S = Acrobot;
  const World w = generate_world("acrobot", 0);
  SstTree<S> tree(S::kSstDeltaNear, S::kSstDeltaDrain, S::kDt);
  tree.set_prune_displaced(false);
  tree.reset({0, 0, 0, 0});
  const GrowthCounts grown = grow_acrobot_tree(tree, w, 20000, 9);
  ASSERT_GT(grown.added, 100);
  EXPECT_GT(grown.rejected, 0);
  EXPECT_EQ(tree.alive_count(), tree.created_count());
  EXPECT_EQ(tree.active_count(), tree.created_count());
  // Displacements happened: more nodes than witnesses, each witness with its latest winner.
  EXPECT_LT(tree.witness_count(), tree.created_count());
  for (std::size_t wi = 0; wi < tree.witness_count(); ++wi)
    EXPECT_GE(tree.witness_representative(static_cast<int>(wi)), 0);
}

TEST(SstTree, ShrunkRadiiMakeNewWitnessesAndKeepTheInvariants) {
  // SST*-style shrinking (MPC-MPNet's stage 3): after set_radii, states that the old δ_drain
  // would have merged into an existing witness found witnesses of their own, so the same
  // growth leaves more witnesses; the witness invariants still hold.
  using S = Acrobot;
  const World w = generate_world("acrobot", 0);
  SstTree<S> fixed(S::kSstDeltaNear, S::kSstDeltaDrain, S::kDt);
  SstTree<S> shrunk(S::kSstDeltaNear, S::kSstDeltaDrain, S::kDt);
  fixed.reset({0, 0, 0, 0});
  shrunk.reset({0, 0, 0, 0});
  grow_acrobot_tree(fixed, w, 5000, 9);
  grow_acrobot_tree(shrunk, w, 5000, 9);
  ASSERT_EQ(fixed.witness_count(), shrunk.witness_count());  // same growth so far
  shrunk.set_radii(S::kSstDeltaNear / 4, S::kSstDeltaDrain / 4);
  EXPECT_DOUBLE_EQ(shrunk.delta_drain(), S::kSstDeltaDrain / 4);
  grow_acrobot_tree(fixed, w, 5000, 10);
  grow_acrobot_tree(shrunk, w, 5000, 10);
  EXPECT_GT(shrunk.witness_count(), fixed.witness_count() + 50);
  EXPECT_GT(shrunk.active_count(), fixed.active_count());
  expect_one_witness_per_active_node(shrunk);
}

// With the goal tested after every step, an edge ends at its first state in the goal region:
// the plan verifies, its last state is in the goal region and no earlier state of its last
// segment is.
TYPED_TEST(SstTest, GoalTestedAtEveryStepEndsTheEdgeInTheGoalAndThePlanVerifies) {
  using S = TypeParam;
  const World w = generate_world(S::kName, 0);
  const auto [start, goal] = reachable_problem<S>(w, 4, 2.5);
  SstSettings s;
  s.goal_check_steps = true;
  const PlanResult res = expect_sst_solves<S>(w, 4, 300000, s);
  ASSERT_FALSE(res.segments.empty());
  // Replay up to the last segment, then step through it.
  auto steps_of = [](const PlanSegment& g) {
    return static_cast<int>(std::lround(g.duration / S::kDt));
  };
  auto control_of = [](const PlanSegment& g) {
    typename S::Control u;
    for (int q = 0; q < S::kControlDim; ++q) u[q] = g.control[q];
    return u;
  };
  typename S::State x = start;
  for (std::size_t i = 0; i + 1 < res.segments.size(); ++i) {
    const int n = steps_of(res.segments[i]);
    ASSERT_EQ(propagate<S>(x, control_of(res.segments[i]), n, w), n);
  }
  const int n = steps_of(res.segments.back());
  int inside_before_end = 0;
  for (int k = 0; k < n; ++k) {
    ASSERT_EQ(propagate<S>(x, control_of(res.segments.back()), 1, w), 1);
    if (k + 1 < n && S::distance(x, goal) <= S::kGoalRadius) ++inside_before_end;
  }
  EXPECT_EQ(inside_before_end, 0);
  EXPECT_LE(S::distance(x, goal), S::kGoalRadius);
}

TEST(Sst, WithoutPruningSolvesAndThePlanVerifies) {
  const AcrobotQuery q = first_acrobot_problem(0);
  const World& w = q.world;
  const Acrobot::State &a = q.start, &b = q.goal;
  Termination t;
  t.time_limit_s = 60;
  t.max_iterations = 300000;
  SstSettings keep;
  keep.prune_displaced = false;
  const PlanResult res = solve_sst<Acrobot>(w, a, b, t, 7, keep);
  ASSERT_TRUE(res.solved);
  const Plan plan = make_plan("acrobot", w, "", q.problem.start, q.problem.goal, 2.0, Acrobot::kDt,
                              res, "sst", 7);
  EXPECT_TRUE(verify_plan(plan).valid) << verify_plan(plan).message;
  // The same seed with pruning keeps a smaller tree for the same number of iterations.
  Termination fixed = t;
  fixed.stop_at_first_solution = false;
  fixed.max_iterations = 30000;
  const auto pruned = solve_sst<Acrobot>(w, a, b, fixed, 7);
  const auto kept = solve_sst<Acrobot>(w, a, b, fixed, 7, keep);
  EXPECT_LT(pruned.tree_size, kept.tree_size);
}
