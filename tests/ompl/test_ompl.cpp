// OMPL baselines (ompl/ompl_planners.hpp): OMPL's control-based SST and RRT solve our problems
// and their plans pass our verifier; seeds make runs repeatable; limits and errors behave.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/ompl/ompl_planners.hpp"
#include "mpcmpnet/plan/verify.hpp"
#include "mpcmpnet/planners/planner.hpp"
#include "mpcmpnet/problems/problems.hpp"
#include "mpcmpnet/propagate/propagate.hpp"
#include "mpcmpnet/systems/registry.hpp"
#include "mpcmpnet/world/generate.hpp"

namespace mpcmpnet {
namespace {

struct Query {
  World world;
  std::vector<double> start, goal;
  double goal_radius = 0, dt = 0;
};

// Obstacle-free world; start at rest; goal = the end of a few random constant-control segments of
// `seconds` each (every propagation fully valid), stopping once the goal is more than 1.2 goal
// radii from the start, so a solution is known to exist and the query is not trivial.
Query easy_query(const std::string& system, double seconds, std::uint64_t seed) {
  return visit_system(system, [&](auto s) {
    using S = decltype(s);
    Query q;
    q.world = make_world(system, 1.0, {});
    typename S::State x{};
    if constexpr (std::is_same_v<S, Quadrotor>) x[6] = 1.0;  // identity quaternion
    q.start.assign(x.begin(), x.end());
    Rng rng(seed);
    const int steps = static_cast<int>(seconds / S::kDt);
    typename S::State y = x;
    for (int segment = 0, attempt = 0; segment < 6 && attempt < 1000; ++attempt) {
      typename S::State z = y;
      if (propagate<S>(z, sample_control<S>(rng), steps, q.world) != steps) continue;
      y = z;
      ++segment;
      if (S::distance(x, y) > 1.2 * S::kGoalRadius) break;
    }
    EXPECT_GT(S::distance(x, y), S::kGoalRadius) << system;
    q.goal.assign(y.begin(), y.end());
    q.goal_radius = S::kGoalRadius;
    q.dt = S::kDt;
    return q;
  });
}

VerifyResult verify(const Query& q, const PlanResult& r, const std::string& planner,
                    std::uint64_t seed) {
  const Plan p = make_plan(q.world.system, q.world, "", q.start, q.goal, q.goal_radius, q.dt, r,
                           planner, seed);
  return verify_plan(p);
}

// Tries seeds 1, 2, 3 (5 s each) until one solves: OMPL's trees wander, and for a few seeds SST
// drifts away from a nearby goal (seen on the quadrotor); every solved run must verify.
void expect_solved_and_verified(const std::string& system, const std::string& planner,
                                double seconds) {
  const Query q = easy_query(system, seconds, 7);
  Termination term;
  term.time_limit_s = 5.0;
  bool any = false;
  for (std::uint64_t seed = 1; seed <= 3 && !any; ++seed) {
    const PlanResult r = solve_ompl(planner, q.world, q.start, q.goal, term, seed);
    std::printf("[ %s %s seed %llu ] solved=%d cost=%.3f s time=%.4f s iterations=%lld tree=%lld\n",
                planner.c_str(), system.c_str(), static_cast<unsigned long long>(seed), r.solved,
                r.cost, r.time_s, static_cast<long long>(r.iterations),
                static_cast<long long>(r.tree_size));
    EXPECT_GT(r.iterations, 0);
    EXPECT_GT(r.tree_size, 0);
    if (!r.solved) {
      EXPECT_TRUE(r.segments.empty());
      EXPECT_EQ(r.first_solution_time_s, -1.0);
      continue;
    }
    any = true;
    EXPECT_FALSE(r.segments.empty());
    EXPECT_GE(r.first_solution_time_s, 0.0);
    EXPECT_LE(r.first_solution_time_s, r.time_s);
    ASSERT_EQ(r.cost_history.size(), 1u);  // stop at the first solution
    EXPECT_NEAR(r.cost_history[0].cost, r.cost, 1e-9);
    double sum = 0;
    for (const PlanSegment& seg : r.segments) sum += seg.duration;
    EXPECT_DOUBLE_EQ(sum, r.cost);
    const VerifyResult v = verify(q, r, planner, seed);
    EXPECT_TRUE(v.valid) << v.message;
    EXPECT_NEAR(v.replay_cost, r.cost, 1e-9);
  }
  EXPECT_TRUE(any) << planner << " solved no easy " << system << " query";
}

TEST(Ompl, SstSolvesEasyAcrobot) {
  expect_solved_and_verified("acrobot", "ompl-sst", 1.0);
}
TEST(Ompl, RrtSolvesEasyAcrobot) {
  expect_solved_and_verified("acrobot", "ompl-rrt", 1.0);
}
TEST(Ompl, SstSolvesEasyCartPole) {
  expect_solved_and_verified("cartpole", "ompl-sst", 1.0);
}
TEST(Ompl, RrtSolvesEasyCartPole) {
  expect_solved_and_verified("cartpole", "ompl-rrt", 1.0);
}
TEST(Ompl, SstSolvesEasyCar) {
  expect_solved_and_verified("car", "ompl-sst", 1.0);
}
TEST(Ompl, RrtSolvesEasyCar) {
  expect_solved_and_verified("car", "ompl-rrt", 1.0);
}
TEST(Ompl, SstSolvesEasyQuadrotor) {
  expect_solved_and_verified("quadrotor", "ompl-sst", 1.0);
}
TEST(Ompl, RrtSolvesEasyQuadrotor) {
  expect_solved_and_verified("quadrotor", "ompl-rrt", 1.0);
}

TEST(Ompl, SameSeedSameResult) {
  const Query q = easy_query("acrobot", 1.0, 3);
  Termination term;
  term.time_limit_s = 10.0;
  for (const char* planner : {"ompl-sst", "ompl-rrt"}) {
    const PlanResult a = solve_ompl(planner, q.world, q.start, q.goal, term, 5);
    const PlanResult b = solve_ompl(planner, q.world, q.start, q.goal, term, 5);
    ASSERT_TRUE(a.solved && b.solved) << planner;
    EXPECT_EQ(a.iterations, b.iterations) << planner;
    EXPECT_EQ(a.tree_size, b.tree_size) << planner;
    EXPECT_EQ(a.cost, b.cost) << planner;
    ASSERT_EQ(a.segments.size(), b.segments.size()) << planner;
    for (std::size_t i = 0; i < a.segments.size(); ++i) {
      EXPECT_EQ(a.segments[i].control, b.segments[i].control);
      EXPECT_EQ(a.segments[i].duration, b.segments[i].duration);
      EXPECT_EQ(a.segments[i].state, b.segments[i].state);
    }
    const PlanResult c = solve_ompl(planner, q.world, q.start, q.goal, term, 6);
    ASSERT_TRUE(c.solved);
    EXPECT_TRUE(c.iterations != a.iterations || c.segments.size() != a.segments.size() ||
                c.segments[0].control != a.segments[0].control)
        << planner << ": another seed gave the identical run";
  }
}

TEST(Ompl, MaxIterationsIsRespected) {
  World w = generate_world("acrobot", 0);
  const std::vector<Problem> problems = generate_problems(w, 1, 1);
  ASSERT_EQ(problems.size(), 1u);
  Termination term;
  term.time_limit_s = 10.0;
  term.max_iterations = 50;
  for (const char* planner : {"ompl-sst", "ompl-rrt"}) {
    const PlanResult r = solve_ompl(planner, w, problems[0].start, problems[0].goal, term, 1);
    if (!r.solved) {
      EXPECT_EQ(r.iterations, 50) << planner;
    }
    EXPECT_LE(r.iterations, 50) << planner;
    EXPECT_LE(r.tree_size, 51) << planner;
  }
}

TEST(Ompl, AnytimeSstImprovesAndStopsAtTheTimeLimit) {
  const Query q = easy_query("acrobot", 1.5, 11);
  Termination term;
  term.time_limit_s = 1.0;
  term.stop_at_first_solution = false;
  const PlanResult r = solve_ompl("ompl-sst", q.world, q.start, q.goal, term, 9);
  ASSERT_TRUE(r.solved);
  EXPECT_GE(r.time_s, 1.0);
  EXPECT_LT(r.time_s, 2.0);
  ASSERT_FALSE(r.cost_history.empty());
  for (std::size_t i = 1; i < r.cost_history.size(); ++i) {
    EXPECT_LT(r.cost_history[i].cost, r.cost_history[i - 1].cost);
    EXPECT_GE(r.cost_history[i].time_s, r.cost_history[i - 1].time_s);
    EXPECT_GE(r.cost_history[i].iteration, r.cost_history[i - 1].iteration);
  }
  EXPECT_NEAR(r.cost_history.back().cost, r.cost, 1e-9);
  EXPECT_DOUBLE_EQ(r.first_solution_time_s, r.cost_history.front().time_s);
  const VerifyResult v = verify(q, r, "ompl-sst", 9);
  EXPECT_TRUE(v.valid) << v.message;

  // A cost bound at the first solution's cost stops right there; the threshold time is recorded.
  Termination bounded = term;
  bounded.time_limit_s = 10.0;
  bounded.cost_bound = r.cost_history.front().cost;
  bounded.record_cost_threshold = r.cost_history.front().cost;
  const PlanResult b = solve_ompl("ompl-sst", q.world, q.start, q.goal, bounded, 9);
  ASSERT_TRUE(b.solved);
  EXPECT_LE(b.cost, bounded.cost_bound + 1e-9);
  EXPECT_LT(b.time_s, 10.0);
  EXPECT_GE(b.threshold_time_s, 0.0);
  EXPECT_LE(b.threshold_time_s, b.time_s);
}

TEST(Ompl, SstOnClutteredAcrobot) {
  World w = generate_world("acrobot", 0);
  const std::vector<Problem> problems = generate_problems(w, 1, 1);
  ASSERT_EQ(problems.size(), 1u);
  Termination term;
  term.time_limit_s = 20.0;
  const PlanResult r = solve_ompl("ompl-sst", w, problems[0].start, problems[0].goal, term, 1);
  std::printf(
      "[ ompl-sst acrobot world 0 problem 0 ] solved=%d cost=%.3f s time=%.3f s "
      "iterations=%lld tree=%lld\n",
      r.solved, r.cost, r.time_s, static_cast<long long>(r.iterations),
      static_cast<long long>(r.tree_size));
  EXPECT_GT(r.iterations, 0);
  EXPECT_GT(r.tree_size, 0);
  if (r.solved) {
    const Plan p = make_plan("acrobot", w, "", problems[0].start, problems[0].goal,
                             Acrobot::kGoalRadius, Acrobot::kDt, r, "ompl-sst", 1);
    const VerifyResult v = verify_plan(p);
    EXPECT_TRUE(v.valid) << v.message;
  } else {
    EXPECT_TRUE(r.segments.empty());
    EXPECT_GE(r.time_s, 20.0);
    EXPECT_EQ(r.first_solution_time_s, -1.0);
  }
}

TEST(Ompl, InvalidStartGivesAnUnsolvedResult) {
  Query q = easy_query("car", 1.0, 1);
  q.start[0] = 100.0;  // off the map
  Termination term;
  term.time_limit_s = 1.0;
  const PlanResult r = solve_ompl("ompl-sst", q.world, q.start, q.goal, term, 1);
  EXPECT_FALSE(r.solved);
  EXPECT_TRUE(r.segments.empty());
  EXPECT_EQ(r.iterations, 0);
}

TEST(Ompl, BadInputsThrow) {
  const Query q = easy_query("car", 1.0, 1);
  Termination term;
  term.time_limit_s = 1.0;
  EXPECT_THROW(solve_ompl("ompl-prm", q.world, q.start, q.goal, term, 1), Error);
  EXPECT_THROW(solve_ompl("sst", q.world, q.start, q.goal, term, 1), Error);
  std::vector<double> short_start(q.start.begin(), q.start.end() - 1);
  EXPECT_THROW(solve_ompl("ompl-sst", q.world, short_start, q.goal, term, 1), Error);
  OmplSettings bad;
  bad.min_steps = 10;
  bad.max_steps = 5;
  EXPECT_THROW(solve_ompl("ompl-rrt", q.world, q.start, q.goal, term, 1, bad), Error);
  EXPECT_TRUE(is_ompl_planner("ompl-sst"));
  EXPECT_TRUE(is_ompl_planner("ompl-rrt"));
  EXPECT_FALSE(is_ompl_planner("sst"));
}

}  // namespace
}  // namespace mpcmpnet
