#pragma once
// Shared helpers of the planner tests: problems solvable by construction, and the check that
// a planner's result is a verified plan.
#include <gtest/gtest.h>

#include <filesystem>

#include "mpcmpnet/plan/verify.hpp"
#include "mpcmpnet/planners/planner.hpp"
#include "mpcmpnet/propagate/propagate.hpp"
#include "temp_dir.hpp"

// A start and a goal reached from it by random controls through `w`, at least
// `min_separation` goal radii apart: solvable by construction.
template <class S>
std::pair<typename S::State, typename S::State> reachable_problem(const mpcmpnet::World& w,
                                                                  std::uint64_t seed,
                                                                  double min_separation = 3.0) {
  using namespace mpcmpnet;
  Rng r(seed);
  while (true) {
    auto start = S::sample_state(r);
    if constexpr (S::kWorkspaceDim == 3)
      for (int i = 7; i < 13; ++i) start[i] = 0;  // quadrotor at rest
    if (!is_valid<S>(start, w)) continue;
    auto goal = start;
    for (int k = 0; k < 40; ++k) {
      auto next = goal;
      if (propagate<S>(next, sample_control<S>(r), S::kSstMaxSteps, w) < S::kSstMaxSteps) continue;
      goal = next;
      if (S::distance(start, goal) > min_separation * S::kGoalRadius) return {start, goal};
    }
  }
}

// The result solves the problem and its plan passes verify.
template <class S>
void expect_verified_plan(const mpcmpnet::World& w, const typename S::State& a,
                          const typename S::State& b, const mpcmpnet::PlanResult& r,
                          const char* planner) {
  using namespace mpcmpnet;
  ASSERT_TRUE(r.solved) << S::kName << " " << planner << " iterations " << r.iterations;
  const Plan p =
      make_plan(S::kName, w, "", std::vector<double>(a.begin(), a.end()),
                std::vector<double>(b.begin(), b.end()), S::kGoalRadius, S::kDt, r, planner, 1);
  const VerifyResult v = verify_plan(p);
  EXPECT_TRUE(v.valid) << S::kName << " " << planner << ": " << v.message;
  EXPECT_NEAR(v.replay_cost, r.cost, 1e-9);
}

// A path in this process's scratch directory (removed when the process ends).
inline std::string test_temp_path(const std::string& name) {
  static const mpcmpnet::test_support::TempDir root("mpcmpnet_tests");
  return (root.path / name).string();
}
