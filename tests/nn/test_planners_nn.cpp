// The learned planners with real networks: an untrained model on every system (stage-wise
// exploration must still solve), and the shipped acrobot model on a standard problem.
#include <gtest/gtest.h>

#include <filesystem>

#include "mpcmpnet/nn/sampler.hpp"
#include "mpcmpnet/nn/torch.hpp"
#include "mpcmpnet/plan/verify.hpp"
#include "mpcmpnet/planners/presets.hpp"
#include "mpcmpnet/problems/problems.hpp"
#include "mpcmpnet/world/generate.hpp"
#include "planning_fixture.hpp"
#include "systems_fixture.hpp"

using namespace mpcmpnet;

namespace {

// MP-Path, then MP-Tree (one thread, batches of 8), with learned stages so short that stage 3
// must solve (an untrained network is useless by construction), each plan verified; returns the
// Tree's result.
template <class S>
PlanResult solve_both_with_short_stages(const World& w, const typename S::State& a,
                                        const typename S::State& b, LearnedSampler<S>& sampler,
                                        const std::string& what, bool return_tree = false) {
  Termination t;
  t.time_limit_s = 120;
  t.max_iterations = 300000;
  auto ps = mpnet_defaults<S>(SteerMode::Path);
  ps.stage1_iterations = 20;
  ps.stage2_iterations = 40;
  expect_verified_plan<S>(w, a, b, solve_mpnet_path<S>(w, a, b, sampler, t, 1, ps),
                          ("mpnet-path" + what).c_str());
  auto ts = mpnet_defaults<S>(SteerMode::Tree);
  ts.batch = 8;
  ts.threads = 1;
  ts.stage1_iterations = 3;
  ts.stage2_iterations = 6;
  t.max_iterations = 50000;
  t.return_tree = return_tree;
  PlanResult r = solve_mpnet_tree<S>(w, a, b, sampler, t, 1, ts);
  expect_verified_plan<S>(w, a, b, r, ("mpnet-tree" + what).c_str());
  return r;
}

}  // namespace

template <class S>
class LearnedPlannerTest : public ::testing::Test {};
TYPED_TEST_SUITE(LearnedPlannerTest, AllSystems, SystemNames);

TYPED_TEST(LearnedPlannerTest, UntrainedModelStillSolvesThroughStagewiseExploration) {
  using S = TypeParam;
  set_torch_threads(1);
  // Small networks keep the test fast; an untrained generator is useless by construction.
  const Json small = {{"generator", {{"hidden", {32, 16}}, {"dropout_layers", {0}}}},
                      {"discriminator", {{"hidden", {32, 16}}}}};
  NeuralModels m = NeuralModels::create_untrained(S::kName, small, 3);
  const World w = generate_world(S::kName, 0);
  m.set_world(w);
  NeuralSampler<S> sampler(m);
  const auto [a, b] = reachable_problem<S>(w, 11);
  // And the Tree's search tree: every live node, parents first, edges ending at nodes.
  const PlanResult r = solve_both_with_short_stages<S>(w, a, b, sampler, "", true);
  ASSERT_TRUE(r.tree.has_value());
  ASSERT_EQ(static_cast<std::int64_t>(r.tree->nodes.size()), r.tree_size);
  EXPECT_EQ(r.tree->nodes[0].state, std::vector<double>(a.begin(), a.end()));
  for (std::size_t i = 1; i < r.tree->nodes.size(); ++i) {
    const PlanTreeNode& n = r.tree->nodes[i];
    ASSERT_TRUE(n.parent >= 0 && n.parent < static_cast<int>(i));
    ASSERT_FALSE(n.edge.empty());
    EXPECT_EQ(n.edge.back().state, n.state);
    EXPECT_GT(n.cost, r.tree->nodes[n.parent].cost);
  }
}

TEST(LearnedPlanner, ShippedAcrobotModelSolvesAStandardProblem) {
  const std::string dir = std::string(MPCMPNET_SOURCE_DIR) + "/models/acrobot";
  if (!std::filesystem::exists(dir + "/model.json")) GTEST_SKIP() << "no shipped acrobot model";
  set_torch_threads(1);
  NeuralModels m = NeuralModels::load(dir, "acrobot");
  const World w = generate_world("acrobot", 0);
  m.set_world(w);
  NeuralSampler<Acrobot> sampler(m);
  const Problem p = generate_problems(w, 1, 1)[0];
  Acrobot::State a, b;
  for (int i = 0; i < 4; ++i) a[i] = p.start[i], b[i] = p.goal[i];
  Termination t;
  t.time_limit_s = 120;
  auto ts = mpnet_defaults<Acrobot>(SteerMode::Tree);
  ts.threads = 2;
  expect_verified_plan<Acrobot>(w, a, b, solve_mpnet_tree<Acrobot>(w, a, b, sampler, t, 1, ts),
                                "mpnet-tree");
  expect_verified_plan<Acrobot>(
      w, a, b,
      solve_mpnet_path<Acrobot>(w, a, b, sampler, t, 1, mpnet_defaults<Acrobot>(SteerMode::Path)),
      "mpnet-path");
}

// An untrained controller on every system: its controls lie within the bounds and its hold
// times within SST's longest edge, deterministically in the seed; the planners' learned stages
// roll them out and stage-wise exploration still solves.
TYPED_TEST(LearnedPlannerTest, UntrainedControllerRollsOutWithinBoundsAndSolves) {
  using S = TypeParam;
  set_torch_threads(1);
  const Json small = {{"generator", {{"hidden", {32, 16}}, {"dropout_layers", {0}}}},
                      {"discriminator", {{"hidden", {32, 16}}}},
                      {"controller", {{"hidden", {32, 16}}, {"heads", 2}}}};
  NeuralModels m = NeuralModels::create_untrained(S::kName, small, 3);
  ASSERT_TRUE(m.has_controller());
  ASSERT_EQ(m.control_dim(), S::kControlDim);
  const World w = generate_world(S::kName, 0);
  m.set_world(w);
  NeuralSampler<S> sampler(m);
  ASSERT_TRUE(sampler.has_controller());
  const auto [a, b] = reachable_problem<S>(w, 11);
  std::vector<typename S::State> from(16, a);
  std::vector<typename S::Control> u(16), u2(16);
  std::vector<int> steps(16), steps2(16);
  sampler.sample_controls(from, b, u, steps, 7);
  sampler.sample_controls(from, b, u2, steps2, 7);
  EXPECT_EQ(u, u2);
  EXPECT_EQ(steps, steps2);
  for (std::size_t i = 0; i < u.size(); ++i) {
    for (int k = 0; k < S::kControlDim; ++k) {
      EXPECT_GE(u[i][k], S::kControlLo[k]);
      EXPECT_LE(u[i][k], S::kControlHi[k]);
    }
    EXPECT_GE(steps[i], 1);
    EXPECT_LE(steps[i], S::kSstMaxSteps);
  }
  solve_both_with_short_stages<S>(w, a, b, sampler, ", controller");
}
