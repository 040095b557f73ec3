// Problem generation (docs/SYSTEMS.md, Planning problems), the plan format and verify.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "mpcmpnet/plan/verify.hpp"
#include "mpcmpnet/problems/problems.hpp"
#include "mpcmpnet/propagate/propagate.hpp"
#include "mpcmpnet/world/generate.hpp"
#include "systems_fixture.hpp"

#include "planning_fixture.hpp"

using namespace mpcmpnet;

namespace {

template <class S>
typename S::State to_state(const std::vector<double>& v) {
  typename S::State x;
  for (int i = 0; i < S::kStateDim; ++i) x[i] = v[i];
  return x;
}

// A plan made by replaying random controls from a valid start; its goal is where it ends.
template <class S>
Plan random_plan(const World& w, std::uint64_t seed, int segments) {
  Rng r(seed);
  typename S::State x;
  // A valid start from which a short random propagation succeeds (not about to crash).
  while (true) {
    x = S::sample_state(r);
    auto y = x;
    if (is_valid<S>(x, w) && propagate<S>(y, sample_control<S>(r), 30, w) == 30) break;
  }
  Plan p;
  p.system = S::kName;
  p.world = w;
  p.world_path = "";
  p.start.assign(x.begin(), x.end());
  p.dt = S::kDt;
  p.goal_radius = S::kGoalRadius;
  for (int attempt = 0; attempt < 500 && static_cast<int>(p.segments.size()) < segments;
       ++attempt) {
    const auto u = sample_control<S>(r);
    const int steps = static_cast<int>(r.uniform_int(1, 30));
    auto y = x;
    if (propagate<S>(y, u, steps, w) != steps) continue;
    x = y;
    PlanSegment s;
    s.control.assign(u.begin(), u.end());
    s.duration = steps * S::kDt;
    s.state.assign(x.begin(), x.end());
    p.cost += s.duration;
    p.segments.push_back(s);
  }
  p.goal.assign(x.begin(), x.end());
  p.solved = true;
  return p;
}
}  // namespace

template <class S>
class ProblemTest : public ::testing::Test {};
TYPED_TEST_SUITE(ProblemTest, AllSystems, SystemNames);

TYPED_TEST(ProblemTest, ProblemsAreValidDistinctAndPrefixStable) {
  using S = TypeParam;
  const World w = generate_world(S::kName, 2);
  const auto ps = generate_problems(w, 30, 7);
  ASSERT_EQ(ps.size(), 30u);
  const auto fewer = generate_problems(w, 10, 7);
  for (int i = 0; i < 10; ++i) {
    EXPECT_EQ(fewer[i].start, ps[i].start);
    EXPECT_EQ(fewer[i].goal, ps[i].goal);
  }
  for (std::size_t i = 0; i < ps.size(); ++i) {
    EXPECT_EQ(ps[i].id, static_cast<int>(i));
    const auto s = to_state<S>(ps[i].start), g = to_state<S>(ps[i].goal);
    EXPECT_TRUE(is_valid<S>(s, w));
    EXPECT_TRUE(is_valid<S>(g, w));
    for (std::size_t j = 0; j < i; ++j) EXPECT_NE(ps[i].goal, ps[j].goal);
    if constexpr (std::is_same_v<S, Acrobot>) {
      EXPECT_EQ(s, (Acrobot::State{0, 0, 0, 0}));
      const auto jg = Acrobot::joints(g);
      EXPECT_GT(jg.ty, 20.0);
      EXPECT_GE(std::hypot(jg.tx, jg.ty + 40.0), 32.0);
      EXPECT_EQ(g[2], 0.0);
    } else if constexpr (std::is_same_v<S, CartPole>) {
      EXPECT_GE(std::fabs(s[0] - g[0]), 24.0);
      EXPECT_EQ(s[1], 0.0);
      EXPECT_EQ(s[3], 0.0);
      EXPECT_LE(std::fabs(s[0]), 24.0);
    } else if constexpr (std::is_same_v<S, Car>) {
      EXPECT_GT(std::hypot(s[0] - g[0], s[1] - g[1]), 27.5);
    } else if constexpr (std::is_same_v<S, Quadrotor>) {
      EXPECT_GT(std::hypot(s[0] - g[0], s[1] - g[1]), 3.0);
      EXPECT_EQ(s[6], 1.0);
      EXPECT_EQ(g[7], 0.0);
    } else {
      static_assert(std::is_same_v<S, DynCar>, "a new system needs its problem rule checked here");
      EXPECT_GT(std::hypot(s[0] - g[0], s[1] - g[1]), 27.5);
      for (int i : {3, 4}) {
        EXPECT_EQ(s[i], 0.0);
        EXPECT_EQ(g[i], 0.0);
      }
    }
  }
  EXPECT_NE(generate_problems(w, 1, 8)[0].goal, ps[0].goal);
}

TYPED_TEST(ProblemTest, ProblemsFileRoundTrip) {
  using S = TypeParam;
  const World w = generate_world(S::kName, 0);
  const auto ps = generate_problems(w, 5, 1);
  const std::string path = test_temp_path(std::string("p_") + S::kName + ".jsonl");
  save_problems(path, ps, w);
  const auto back = load_problems(path, S::kName);
  ASSERT_EQ(back.size(), ps.size());
  for (std::size_t i = 0; i < ps.size(); ++i) {
    EXPECT_EQ(back[i].start, ps[i].start);
    EXPECT_EQ(back[i].goal, ps[i].goal);
  }
}

TYPED_TEST(ProblemTest, ReplayedPlanVerifiesAndRoundTrips) {
  using S = TypeParam;
  const World w = generate_world(S::kName, 1);
  const Plan p = random_plan<S>(w, 42, 6);
  ASSERT_FALSE(p.segments.empty());
  const VerifyResult v = verify_plan(p);
  EXPECT_TRUE(v.valid) << v.message;
  EXPECT_NEAR(v.replay_cost, p.cost, 1e-9);
  const std::string path = test_temp_path(std::string("plan_") + S::kName + ".json");
  save_plan(path, p, /*inline_world=*/true);
  const Plan back = load_plan(path);
  EXPECT_EQ(back.segments.size(), p.segments.size());
  EXPECT_TRUE(verify_plan(back).valid) << verify_plan(back).message;
}

TYPED_TEST(ProblemTest, VerifyRejectsTamperedPlans) {
  using S = TypeParam;
  const World w = generate_world(S::kName, 1);
  const Plan good = random_plan<S>(w, 43, 5);
  ASSERT_GE(good.segments.size(), 2u);
  {
    Plan p = good;  // a recorded state that the controls do not reach
    p.segments[1].state[0] += 0.01;
    const auto v = verify_plan(p);
    EXPECT_FALSE(v.valid);
    EXPECT_NE(v.message.find("segment 1"), std::string::npos) << v.message;
  }
  {
    Plan p = good;  // a different control
    p.segments[0].control[0] =
        p.segments[0].control[0] > 0.5 * (S::kControlLo[0] + S::kControlHi[0]) ? S::kControlLo[0]
                                                                               : S::kControlHi[0];
    EXPECT_FALSE(verify_plan(p).valid);
  }
  {
    Plan p = good;  // control out of bounds
    p.segments[0].control[0] = S::kControlHi[0] + 1.0;
    const auto v = verify_plan(p);
    EXPECT_FALSE(v.valid);
    EXPECT_NE(v.message.find("outside its bounds"), std::string::npos) << v.message;
  }
  {
    Plan p = good;  // not a whole number of steps
    p.segments[0].duration += 0.3 * S::kDt;
    EXPECT_FALSE(verify_plan(p).valid);
  }
  {
    Plan p = good;  // goal moved away
    auto g = to_state<S>(p.goal);
    auto far = S::sample_state(*std::make_unique<Rng>(5));
    if (S::distance(g, far) < 3 * S::kGoalRadius) far[0] = -far[0];
    if (S::distance(g, far) > S::kGoalRadius) {
      p.goal.assign(far.begin(), far.end());
      const auto v = verify_plan(p);
      EXPECT_FALSE(v.valid);
      EXPECT_NE(v.message.find("from the goal"), std::string::npos) << v.message;
    }
  }
  {
    Plan p = good;  // wrong cost
    p.cost += 1.0;
    EXPECT_FALSE(verify_plan(p).valid);
  }
}

TEST(Verify, CollisionIsReportedWithTheSegment) {
  // Car driving straight into an obstacle.
  World w = make_world("car", 8, {{10, 0, 0}});
  Plan p;
  p.system = "car";
  p.world = w;
  p.start = {0, 0, 0};
  p.goal = {20, 0, 0};
  p.dt = Car::kDt;
  p.goal_radius = 2;
  p.solved = true;
  PlanSegment s;
  s.control = {2.0, 0.0};
  s.duration = 10.0;
  s.state = {20, 0, 0};
  p.segments = {s};
  p.cost = 10;
  const auto v = verify_plan(p);
  EXPECT_FALSE(v.valid);
  EXPECT_NE(v.message.find("segment 0"), std::string::npos);
  EXPECT_NE(v.message.find("collision"), std::string::npos) << v.message;
}

// A plan file's search tree is checked when read: parents before children, the root at the
// start, every edge ending at its node's state.
TEST(Plans, BadTreesAreAClearError) {
  const World w = generate_world("car", 0);
  Json j;
  j["system"] = "car";
  j["world"] = world_to_json(w);
  j["start"] = {0, 0, 0};
  j["goal"] = {1, 1, 0};
  j["segments"] = Json::array();
  const Json seg = {{"control", {1.0, 0.0}}, {"duration", 0.1}, {"state", {0.1, 0, 0}}};
  const auto tree = [&](int parent1, const Json& root_state, const Json& end_state) {
    Json e = seg;
    e["state"] = end_state;
    return Json{{"nodes",
                 {{{"parent", -1}, {"cost", 0}, {"state", root_state}, {"edge", Json::array()}},
                  {{"parent", parent1}, {"cost", 0.1}, {"state", {0.1, 0, 0}}, {"edge", {e}}}}}};
  };
  const auto expect_error = [&](const Json& t, const std::string& needle) {
    Json k = j;
    k["tree"] = t;
    try {
      plan_from_json(k, "p.json");
      FAIL() << t.dump();
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  Json ok = j;
  ok["tree"] = tree(0, {0, 0, 0}, {0.1, 0, 0});
  const Plan p = plan_from_json(ok, "p.json");
  ASSERT_TRUE(p.tree.has_value());
  EXPECT_EQ(p.tree->nodes.size(), 2u);
  expect_error(tree(1, {0, 0, 0}, {0.1, 0, 0}), "node 1: \"parent\"");
  expect_error(tree(-1, {0, 0, 0}, {0.1, 0, 0}), "only the root");
  expect_error(tree(0, {5, 0, 0}, {0.1, 0, 0}), "the root must be the plan's start");
  expect_error(tree(0, {0, 0, 0}, {0.2, 0, 0}), "the edge must end at the node's state");
  expect_error(Json{{"nodes", Json::array()}}, "non-empty");
  expect_error(Json::array(), "tree: must be an object");
}

TEST(Plans, BadInputIsAClearError) {
  const World w = generate_world("car", 0);
  const std::string wp = test_temp_path("car_world.json");
  save_world(wp, w);
  auto base = [&] {
    Json j;
    j["system"] = "car";
    j["world"] = wp;
    j["start"] = {0, 0, 0};
    j["goal"] = {1, 1, 0};
    j["segments"] = Json::array();
    return j;
  };
  auto expect_error = [](const Json& j, const std::string& needle) {
    try {
      plan_from_json(j, "p.json");
      FAIL() << j.dump();
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  EXPECT_NO_THROW(plan_from_json(base(), "p.json"));
  Json j = base();
  j["start"] = {0, 0};
  expect_error(j, "expected 3");
  j = base();
  j["goal"] = {0, nullptr, 0};
  expect_error(j, "finite");
  j = base();
  j["system"] = "quadrotor";
  expect_error(j, "world is for 'car'");
  j = base();
  j["segments"] = Json::array({Json{{"control", {1.0}}, {"duration", 0.1}, {"state", {0, 0, 0}}}});
  expect_error(j, "segment 0");
  j = base();
  j["world"] = test_temp_path("missing_world.json");
  expect_error(j, "cannot open");
  // A segment's stage is 1, 2 or 3; the first solution's stage times are 3 durations.
  const Json seg{{"control", {1.0, 0.0}}, {"duration", 0.1}, {"state", {0, 0, 0}}};
  j = base();
  j["segments"] = Json::array({seg});
  j["segments"][0]["stage"] = 2;
  EXPECT_EQ(plan_from_json(j, "p.json").segments[0].stage, SegmentStage::kShooting);
  j["segments"][0]["stage"] = 4;
  expect_error(j, "\"stage\"");
  j = base();
  j["stats"] = Json{{"first_solution_stage_time_s", {1.0, 2.0}}};
  expect_error(j, "first_solution_stage_time_s");
}
