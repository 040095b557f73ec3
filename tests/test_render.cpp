// Rendering of worlds and plans (viz/render.hpp): SVG structure, one obstacle shape per box per
// workspace panel, failure marking, PNG output through rsvg-convert, and clear errors.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>
#include <string>
#include <vector>

#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/core/io.hpp"
#include "mpcmpnet/plan/plan.hpp"
#include "mpcmpnet/planners/sst.hpp"
#include "mpcmpnet/propagate/propagate.hpp"
#include "mpcmpnet/systems/registry.hpp"
#include "mpcmpnet/viz/render.hpp"
#include "mpcmpnet/world/generate.hpp"
#include "temp_dir.hpp"

namespace mpcmpnet {
namespace {

namespace fs = std::filesystem;

std::size_t count_occurrences(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t pos = s.find(what); pos != std::string::npos; pos = s.find(what, pos + 1)) ++n;
  return n;
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

void expect_well_formed(const std::string& svg) {
  EXPECT_TRUE(svg.rfind("<svg", 0) == 0 || svg.rfind("<?xml", 0) == 0) << svg.substr(0, 80);
  EXPECT_TRUE(ends_with(svg, "</svg>\n") || ends_with(svg, "</svg>"));
  EXPECT_EQ(count_occurrences(svg, "<svg"), 1u);
  EXPECT_EQ(count_occurrences(svg, "<g"), count_occurrences(svg, "</g>"));
  EXPECT_EQ(svg.find("nan"), std::string::npos);
  EXPECT_EQ(svg.find("inf"), std::string::npos);
}

// Workspace panels: the quadrotor has three (top and side views, and the 3-D view).
std::size_t workspace_panels(const std::string& system) {
  return system == "quadrotor" ? 3 : 1;
}
// Obstacle shapes per box: one per 2-D panel, and the three visible faces in a 3-D view.
std::size_t obstacle_shapes_per_box(const std::string& system) {
  return system == "quadrotor" ? 2 + 3 : 1;
}

using mpcmpnet::test_support::TempDir;

std::string read_bytes(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

template <class S>
std::vector<double> to_vec(const typename S::State& x) {
  return std::vector<double>(x.begin(), x.end());
}

struct HandSegment {
  std::vector<double> control;
  double duration;
};

// A small plan by hand: segment end states filled by replaying with propagate<S>. A segment
// that would become invalid is shortened to its valid steps (and the plan ends there), so the
// plan is executable, unless `keep_invalid` (to exercise the failure marking).
template <class S>
Plan make_plan(const World& w, const typename S::State& start, const typename S::State& goal,
               const std::vector<HandSegment>& segs, bool keep_invalid = false) {
  Plan p;
  p.system = S::kName;
  p.world = w;
  p.start = to_vec<S>(start);
  p.goal = to_vec<S>(goal);
  p.goal_radius = S::kGoalRadius;
  p.dt = S::kDt;
  p.stats.planner = "hand-made";
  typename S::State x = start;
  for (const HandSegment& hs : segs) {
    typename S::Control u;
    for (int i = 0; i < S::kControlDim; ++i) u[i] = hs.control[i];
    const int steps = static_cast<int>(std::llround(hs.duration / S::kDt));
    const int done = propagate<S>(x, u, steps, w);
    PlanSegment seg;
    seg.control = hs.control;
    seg.duration = (keep_invalid ? steps : done) * S::kDt;
    seg.state = to_vec<S>(x);
    if (seg.duration > 0) {
      p.segments.push_back(seg);
      p.cost += seg.duration;
    }
    if (done < steps) break;
  }
  return p;
}

// The first of the candidate starts from which all the hand-made segments are valid.
template <class S>
Plan first_executable(const World& w, const std::vector<typename S::State>& starts,
                      const std::vector<HandSegment>& segs,
                      typename S::State (*goal_of)(const typename S::State&)) {
  for (const auto& x : starts) {
    if (!is_valid<S>(x, w)) continue;
    Plan p = make_plan<S>(w, x, goal_of(x), segs);
    if (p.segments.size() == segs.size()) return p;
  }
  ADD_FAILURE() << "no candidate start gives an executable hand-made plan for " << S::kName;
  return make_plan<S>(w, starts.front(), goal_of(starts.front()), segs);
}

Plan plan_for(const std::string& system, const World& w) {
  return visit_system(system, [&](auto s) -> Plan {
    using S = decltype(s);
    using State = typename S::State;
    if constexpr (std::is_same_v<S, Acrobot>) {
      // Every acrobot problem starts hanging, and obstacles may sit close to that pose: try
      // swings of decreasing size, both ways, until one stays clear.
      for (double d : {1.0, 0.6, 0.4, 0.25})
        for (double a : {4.0, 2.0, 1.0})
          for (double sign : {1.0, -1.0}) {
            const double u = sign * a;
            Plan p = make_plan<S>(w, {0, 0, 0, 0}, {sign * 2.6, sign * 0.4, 0, 0},
                                  {{{u}, d}, {{-u}, 0.8 * d}, {{u}, 1.2 * d}, {{0.0}, 0.5}});
            if (p.segments.size() == 4) return p;
          }
      ADD_FAILURE() << "no executable acrobot plan";
      return Plan{};
    } else if constexpr (std::is_same_v<S, CartPole>) {
      std::vector<State> c;
      for (double x0 : {-20.0, -15.0, -24.0, -10.0, -5.0, 0.0}) c.push_back({x0, 0, 0, 0});
      return first_executable<S>(w, c,
                                 {{{300.0}, 0.6}, {{-200.0}, 0.8}, {{150.0}, 0.6}, {{-300.0}, 0.4}},
                                 [](const State& x) -> State {
                                   return {x[0] + 25, 0, kPi, 0};
                                 });
    } else if constexpr (std::is_same_v<S, Car>) {
      std::vector<State> c;
      for (double y0 : {-28.0, -20.0, -12.0, 0.0, 12.0})
        for (double x0 : {-18.0, -8.0, 0.0, 8.0}) c.push_back({x0, y0, -kPi / 2});
      return first_executable<S>(
          w, c, {{{2.0, 0.0}, 4.0}, {{2.0, 0.4}, 5.0}, {{1.5, -0.5}, 6.0}, {{2.0, 0.1}, 5.0}},
          [](const State& x) -> State {
            return {x[0] + 8, x[1] + 30, 0.5};
          });
    } else {
      std::vector<State> c;
      for (double z0 : {-3.0, -1.0, 1.0, 3.0})
        for (double x0 : {-3.0, 0.0, 3.0})
          for (double y0 : {-3.0, 0.0, 3.0}) {
            State x{};
            x[0] = x0;
            x[1] = y0;
            x[2] = z0;
            x[6] = 1.0;
            c.push_back(x);
          }
      return first_executable<S>(w, c,
                                 {{{-10.5, 0.4, 0.0, 0.2}, 1.0},
                                  {{-9.0, -0.6, 0.3, 0.0}, 1.0},
                                  {{-10.0, 0.2, -0.3, -0.2}, 1.2}},
                                 [](const State& x) -> State {
                                   State g = x;
                                   g[0] += 2;
                                   g[1] += 1;
                                   g[2] += 1;
                                   return g;
                                 });
    }
  });
}

class RenderSystem : public ::testing::TestWithParam<std::string> {};

TEST_P(RenderSystem, WorldOnly) {
  const World w = generate_world(GetParam(), 0);
  const std::string svg = render_svg(w, nullptr);
  expect_well_formed(svg);
  EXPECT_EQ(count_occurrences(svg, "class=\"obstacle\""),
            w.boxes.size() * obstacle_shapes_per_box(GetParam()));
  EXPECT_EQ(count_occurrences(svg, "class=\"pose\""), 0u);
  EXPECT_EQ(count_occurrences(svg, "class=\"path\""), 0u);
  EXPECT_EQ(count_occurrences(svg, "class=\"failure\""), 0u);
  // World only: no state panel, just the workspace panel(s).
  EXPECT_EQ(count_occurrences(svg, "class=\"panel\""), workspace_panels(GetParam()));
}

TEST_P(RenderSystem, WithPlan) {
  const World w = generate_world(GetParam(), 0);
  const Plan plan = plan_for(GetParam(), w);
  ASSERT_GE(plan.segments.size(), 2u) << "the hand-made plan became invalid too early";
  RenderOptions opt;
  opt.title = "test <" + GetParam() + "> & co";
  const std::string svg = render_svg(w, &plan, opt);
  expect_well_formed(svg);
  EXPECT_EQ(count_occurrences(svg, "class=\"obstacle\""),
            w.boxes.size() * obstacle_shapes_per_box(GetParam()));
  EXPECT_GT(count_occurrences(svg, "class=\"pose\""), 0u);
  EXPECT_GT(count_occurrences(svg, "class=\"path\""), 0u);
  EXPECT_GT(count_occurrences(svg, "class=\"start\""), 0u);
  EXPECT_GT(count_occurrences(svg, "class=\"goal\""), 0u);
  EXPECT_EQ(count_occurrences(svg, "class=\"failure\""), 0u);  // the plan is executable
  EXPECT_EQ(count_occurrences(svg, "class=\"panel\""), workspace_panels(GetParam()) + 1);
  EXPECT_NE(svg.find("test &lt;" + GetParam() + "&gt; &amp; co"), std::string::npos);
  EXPECT_NE(svg.find(std::to_string(plan.segments.size()) + " segments"), std::string::npos);

  RenderOptions no_state = opt;
  no_state.state_panel = false;
  const std::string ws_only = render_svg(w, &plan, no_state);
  expect_well_formed(ws_only);
  EXPECT_EQ(count_occurrences(ws_only, "class=\"panel\""), workspace_panels(GetParam()));
  EXPECT_EQ(count_occurrences(ws_only, "class=\"obstacle\""),
            w.boxes.size() * obstacle_shapes_per_box(GetParam()));
}

TEST_P(RenderSystem, WritesSvgAndPng) {
  const World w = generate_world(GetParam(), 0);
  const Plan plan = plan_for(GetParam(), w);
  TempDir dir;
  const fs::path svg_path = dir.path / (GetParam() + ".svg");
  render_to_file(w, &plan, svg_path.string());
  EXPECT_EQ(read_bytes(svg_path), render_svg(w, &plan));

  const fs::path png_path = dir.path / "sub" / (GetParam() + ".png");
  render_to_file(w, &plan, png_path.string());
  const std::string png = read_bytes(png_path);
  ASSERT_GE(png.size(), 8u);
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));

  const fs::path world_png = dir.path / (GetParam() + "-world.png");
  render_to_file(w, nullptr, world_png.string());
  EXPECT_EQ(read_bytes(world_png).substr(0, 4), std::string("\x89PNG", 4));
  // No temporary files are left beside the pictures.
  std::size_t files = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir.path))
    if (e.is_regular_file()) ++files;
  EXPECT_EQ(files, 3u);
}

// The rectangles (x, y, w, h) of the k-th goal-region path of an SVG, in pixels.
std::vector<std::array<double, 4>> region_rects(const std::string& svg, std::size_t k) {
  std::size_t pos = 0;
  for (std::size_t i = 0; i <= k; ++i) {
    pos = svg.find("<path class=\"goal-region\" d=\"", pos + (i ? 1 : 0));
    if (pos == std::string::npos) return {};
  }
  const std::size_t begin = svg.find("d=\"", pos) + 3, end = svg.find('"', begin);
  const std::string d = svg.substr(begin, end - begin);
  static const std::regex cell(R"(M([-0-9.]+) ([-0-9.]+)h([-0-9.]+)v([-0-9.]+)h[-0-9.]+Z)");
  std::vector<std::array<double, 4>> out;
  for (auto it = std::sregex_iterator(d.begin(), d.end(), cell); it != std::sregex_iterator(); ++it)
    out.push_back(
        {std::stod((*it)[1]), std::stod((*it)[2]), std::stod((*it)[3]), std::stod((*it)[4])});
  return out;
}

bool inside(const std::vector<std::array<double, 4>>& rects, double x, double y, double tol) {
  for (const auto& r : rects)
    if (x >= r[0] - tol && x <= r[0] + r[2] + tol && y >= r[1] - tol && y <= r[1] + r[3] + tol)
      return true;
  return false;
}

// The centres of the SVG's circles of a class, in order.
std::vector<std::array<double, 2>> circles(const std::string& svg, const std::string& cls) {
  const std::regex c("<circle class=\"" + cls + R"re(" cx="([-0-9.]+)" cy="([-0-9.]+)")re");
  std::vector<std::array<double, 2>> out;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), c); it != std::sregex_iterator();
       ++it)
    out.push_back({std::stod((*it)[1]), std::stod((*it)[2])});
  return out;
}

// The goal region drawn in each 2-D panel is the projection of the system's goal region under
// its metric: with the goal moved off the plan's end by less than the goal radius, in the
// coordinates a panel draws and in those it does not (velocities), the end is drawn inside the
// region in every panel (the cart-pole's end, 1.4 away in (x, θ), lies outside the small disc
// the state panel used to draw); the start, farther than the radius, is outside.
TEST_P(RenderSystem, GoalRegionIsTheProjectionOfTheMetric) {
  const World w = generate_world(GetParam(), 0);
  Plan plan = plan_for(GetParam(), w);
  ASSERT_GE(plan.segments.size(), 2u);
  std::vector<double> goal = plan.segments.back().state;
  visit_system(GetParam(), [&](auto s) {
    using S = decltype(s);
    if constexpr (std::is_same_v<S, CartPole>) {
      goal[0] += 1.0;  // distance √2 of 1.5, all of it in the drawn (x, θ)
      goal[2] = wrap_angle(goal[2] + 1.0);
    } else if constexpr (std::is_same_v<S, Acrobot>) {
      goal[2] += 3.0;  // velocities: not part of the metric
      goal[3] -= 2.0;
    } else if constexpr (std::is_same_v<S, Car>) {
      goal[0] += 1.0;
      goal[2] = wrap_angle(goal[2] + 1.2);
    } else {
      goal[2] += 1.5;  // height
      goal[7] += 1.0;  // a velocity, weighted 0.3
    }
    typename S::State g, e;
    for (int i = 0; i < S::kStateDim; ++i) {
      g[i] = goal[i];
      e[i] = plan.segments.back().state[i];
    }
    ASSERT_LT(S::distance(e, g), S::kGoalRadius);
  });
  plan.goal = goal;
  const std::string svg = render_svg(w, &plan);
  expect_well_formed(svg);
  const std::size_t panels2d = GetParam() == "quadrotor" ? 3 : 2;  // workspace view(s) + state
  const auto ends = circles(svg, "segment-end");
  const std::size_t n = plan.segments.size();
  ASSERT_EQ(ends.size(), panels2d * n);
  const auto starts = circles(svg, "start");
  for (std::size_t k = 0; k < panels2d; ++k) {
    const auto rects = region_rects(svg, k);
    ASSERT_FALSE(rects.empty()) << "panel " << k;
    const auto& end = ends[(k + 1) * n - 1];
    EXPECT_TRUE(inside(rects, end[0], end[1], 2.5))
        << "panel " << k << " end " << end[0] << "," << end[1];
  }
  // The cart-pole's start, 26 along the track from the goal, is outside in its state panel.
  if (GetParam() == "cartpole") {
    ASSERT_FALSE(starts.empty());
    EXPECT_FALSE(inside(region_rects(svg, 1), starts.back()[0], starts.back()[1], 0));
  }
}

INSTANTIATE_TEST_SUITE_P(AllSystems, RenderSystem,
                         ::testing::Values("acrobot", "cartpole", "car", "quadrotor"),
                         [](const auto& info) { return info.param; });

TEST(Render, MarksInvalidReplay) {
  // Cart-pole pushed at full force for 3 s leaves the track (x > 30): the replay stops.
  const World w = make_world("cartpole", 4.0, {});
  const Plan plan =
      make_plan<CartPole>(w, {0, 0, 0, 0}, {20, 0, 0, 0}, {{{300.0}, 1.0}, {{300.0}, 3.0}},
                          /*keep_invalid=*/true);
  ASSERT_EQ(plan.segments.size(), 2u);
  const std::string svg = render_svg(w, &plan);
  expect_well_formed(svg);
  EXPECT_GT(count_occurrences(svg, "class=\"failure\""), 0u);
  EXPECT_NE(svg.find("replay invalid in segment 1"), std::string::npos);
  EXPECT_EQ(count_occurrences(svg, "class=\"obstacle\""), 0u);
}

TEST(Render, InvalidStartIsMarked) {
  const World w = make_world("acrobot", 6.0, {{0.0, -20.0, 0.0}});  // on the hanging links
  Plan plan = make_plan<Acrobot>(w, {0, 0, 0, 0}, {kPi, 0, 0, 0}, {}, true);
  plan.segments.push_back({{1.0}, 0.2, {0, 0, 0, 0}});
  const std::string svg = render_svg(w, &plan);
  expect_well_formed(svg);
  EXPECT_GT(count_occurrences(svg, "class=\"failure\""), 0u);
  EXPECT_NE(svg.find("start state invalid"), std::string::npos);
}

TEST(Render, EmptyPlanAndNoPoses) {
  const World w = generate_world("car", 0);
  Plan plan = plan_for("car", w);
  plan.segments.clear();
  plan.cost = 0;
  RenderOptions opt;
  opt.robot_poses = 0;
  const std::string svg = render_svg(w, &plan, opt);
  expect_well_formed(svg);
  EXPECT_EQ(count_occurrences(svg, "class=\"pose\""), 0u);
  EXPECT_GT(count_occurrences(svg, "class=\"start\""), 0u);
}

// A plan whose segments carry their stage is drawn per stage, with a legend entry for each stage
// it has; without stages, one path colour and no stage legend.
TEST(Render, StagesColourThePath) {
  const World w = generate_world("car", 0);
  Plan plan = plan_for("car", w);
  ASSERT_GE(plan.segments.size(), 2u);
  const std::string plain = render_svg(w, &plan);
  EXPECT_EQ(plain.find("stage 3: search"), std::string::npos);
  plan.segments.front().stage = SegmentStage::kCem;
  for (std::size_t k = 1; k < plan.segments.size(); ++k)
    plan.segments[k].stage = SegmentStage::kSearch;
  const std::string svg = render_svg(w, &plan);
  expect_well_formed(svg);
  EXPECT_NE(svg.find("stage 1: CEM towards targets"), std::string::npos);
  EXPECT_NE(svg.find("stage 3: search"), std::string::npos);
  EXPECT_EQ(svg.find("stage 2: random shooting"), std::string::npos);
  EXPECT_NE(svg.find("stroke=\"#9c755f\""), std::string::npos);  // the search colour
  EXPECT_GT(count_occurrences(svg, "class=\"path\""), count_occurrences(plain, "class=\"path\""));
}

// Many segments: no segment-end markers (they would hide the path).
TEST(Render, ManySegmentsDrawNoMarkers) {
  const World w = make_world("car", 8.0, {});
  std::vector<HandSegment> segs(60, HandSegment{{0.5, 0.0}, 0.1});
  const Plan plan = make_plan<Car>(w, {0, 0, 0}, {0, 0, 0}, segs);
  ASSERT_EQ(plan.segments.size(), 60u);
  const std::string svg = render_svg(w, &plan);
  EXPECT_EQ(count_occurrences(svg, "class=\"segment-end\""), 0u);
}

TEST(Render, LongPlanIsDecimated) {
  // 60 s of car driving at dt = 0.002 is 30 000 states; the drawn path stays small.
  const World w = make_world("car", 8.0, {});
  const Plan plan = make_plan<Car>(w, {0, 0, 0}, {0, 0, 0}, {{{0.5, 0.3}, 60.0}});
  ASSERT_EQ(plan.segments.size(), 1u);
  const std::string svg = render_svg(w, &plan);
  expect_well_formed(svg);
  EXPECT_LT(svg.size(), 400000u);
}

// The quadrotor's 3-D view: the three visible faces of every box, the floor shadow of the path,
// and the parts of the path an obstacle hides drawn dashed (a path behind a box that covers the
// view of it).
TEST(Render, QuadrotorHas3dViewWithHiddenParts) {
  // One box between the camera (from +x, −y, above) and a straight climb at x = y = 0 from
  // z = −2 to about −1.
  World w = make_world("quadrotor", 1.0, {{1.2, -2.0, -0.2}});
  Quadrotor::State x{};
  x[2] = -2.0;
  x[6] = 1.0;
  Quadrotor::State g = x;
  g[2] = 3.0;
  const Plan plan =
      make_plan<Quadrotor>(w, x, g, {{{-12.0, 0, 0, 0}, 1.0}, {{-9.0, 0, 0, 0}, 0.6}});
  ASSERT_EQ(plan.segments.size(), 2u);
  const std::string svg = render_svg(w, &plan);
  expect_well_formed(svg);
  EXPECT_NE(svg.find("3-D view"), std::string::npos);
  EXPECT_EQ(count_occurrences(svg, "class=\"obstacle\""), 2u + 3u);
  EXPECT_EQ(count_occurrences(svg, "class=\"shadow\""), 1u);
  EXPECT_GE(count_occurrences(svg, "class=\"path-hidden\""), 1u);
  EXPECT_EQ(count_occurrences(svg, "class=\"drop-line\""), 4u);  // start and goal: line + foot
  // Without the box nothing is hidden.
  const World open = make_world("quadrotor", 1.0, {});
  const std::string clear = render_svg(open, &plan);
  EXPECT_EQ(count_occurrences(clear, "class=\"path-hidden\""), 0u);
}

// render --tree: the tree a planner returns (Termination::return_tree) is drawn in every panel,
// edges as one path and nodes as one path of dots; asking for it on a plan without a tree fails.
TEST(Render, DrawsTheSearchTree) {
  const World w = make_world("car", 8.0, {{10.0, 0.0, 0.0}});
  Termination term;
  term.max_iterations = 300;
  term.stop_at_first_solution = false;
  term.time_limit_s = 60;
  term.return_tree = true;
  const Car::State start{-20, 0, 0}, goal{20, 0, 0};
  const PlanResult r = solve_sst<Car>(w, start, goal, term, 3);
  ASSERT_TRUE(r.tree.has_value());
  const Plan plan =
      mpcmpnet::make_plan("car", w, "", to_vec<Car>(start), to_vec<Car>(goal), r, "sst", 3);
  RenderOptions opt;
  opt.tree = true;
  const std::string svg = render_svg(w, &plan, opt);
  expect_well_formed(svg);
  EXPECT_EQ(count_occurrences(svg, "class=\"tree-edges\""), 2u);  // workspace + state panel
  EXPECT_EQ(count_occurrences(svg, "class=\"tree-nodes\""), 2u);
  EXPECT_NE(svg.find("search tree (" + std::to_string(r.tree->nodes.size()) + " nodes)"),
            std::string::npos);
  // One dot per node.
  const std::size_t a = svg.find("class=\"tree-nodes\" d=\""), b = svg.find('"', a + 24);
  EXPECT_EQ(count_occurrences(svg.substr(a, b - a), "h0"), r.tree->nodes.size());
  EXPECT_EQ(render_svg(w, &plan).find("tree-edges"), std::string::npos);  // only when asked
  Plan no_tree = plan;
  no_tree.tree.reset();
  EXPECT_THROW(render_svg(w, &no_tree, opt), Error);
}

TEST(Render, RejectsMismatchedPlans) {
  const World w = generate_world("acrobot", 0);
  Plan plan = plan_for("acrobot", w);
  Plan wrong_system = plan;
  wrong_system.system = "car";
  EXPECT_THROW(render_svg(w, &wrong_system), Error);
  Plan short_start = plan;
  short_start.start.pop_back();
  EXPECT_THROW(render_svg(w, &short_start), Error);
  Plan bad_control = plan;
  bad_control.segments[0].control.push_back(1.0);
  EXPECT_THROW(render_svg(w, &bad_control), Error);
  World unknown = w;
  unknown.system = "unicycle";
  EXPECT_THROW(render_svg(unknown, nullptr), Error);
}

TEST(Render, FileErrorsAreClear) {
  const World w = generate_world("car", 0);
  TempDir dir;
  try {
    render_to_file(w, nullptr, (dir.path / "picture.jpg").string());
    FAIL() << "expected an error for .jpg";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("picture.jpg"), std::string::npos);
  }
  // The target's folder cannot be created (a file is in the way): rsvg-convert fails.
  write_file_atomic((dir.path / "blocker").string(), "x");
  const std::string bad = (dir.path / "blocker" / "out.png").string();
  try {
    render_to_file(w, nullptr, bad);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mpcmpnet
