#pragma once
// Second-order car (docs/SYSTEMS.md, Dynamic car): OMPL.app's DynamicCarPlanning, in the car's
// workspace, obstacle rule and problem rule. State (x, y, θ, v, φ): position, heading
// (counter-clockwise, ẏ = v·sin θ), speed and steering angle; controls (u0, u1): the rates of v
// and φ. ẋ = v cos θ, ẏ = v sin θ, θ̇ = v·m/L·tan φ, v̇ = u0, φ̇ = u1, with m = L = 1.
// Bounds as OMPL.app's: v ∈ [−1, 1], φ ∈ [−30°, 30°], u0 ∈ [−0.5, 0.5], u1 ∈ [−2°, 2°] per
// second; its integration step, 0.01 s; its metric, the compound space's (SE2 weight 1 with
// the heading at 0.5, (v, φ) at 0.3). The body is the car's 2 × 1 rectangle.
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "mpcmpnet/core/math.hpp"
#include "mpcmpnet/core/rng.hpp"
#include "mpcmpnet/systems/benchmark.hpp"
#include "mpcmpnet/systems/drawing.hpp"
#include "mpcmpnet/world/collision.hpp"
#include "mpcmpnet/world/rules.hpp"

namespace mpcmpnet {

struct DynCar {
  static constexpr const char* kName = "dyncar";
  static constexpr int kStateDim = 5;    // (x, y, θ, v, φ)
  static constexpr int kControlDim = 2;  // (v̇, φ̇)
  static constexpr int kWorkspaceDim = 2;
  using State = std::array<double, kStateDim>;
  using Control = std::array<double, kControlDim>;

  static constexpr double kMaxSteer = kPi * 30.0 / 180.0;     // φ bound
  static constexpr double kMaxSteerRate = kPi * 2.0 / 180.0;  // u1 bound, rad/s
  static constexpr double kMass = 1.0, kAxleDistance = 1.0;   // m and L

  static constexpr double kDt = 0.01;
  static constexpr double kGoalRadius = 2.0;
  static constexpr State kStateLo{-25.0, -35.0, -kPi, -1.0, -kMaxSteer};
  static constexpr State kStateHi{25.0, 35.0, kPi, 1.0, kMaxSteer};
  static constexpr std::array<bool, kStateDim> kIsAngle{false, false, true, false, false};
  static constexpr Control kControlLo{-0.5, -kMaxSteerRate};
  static constexpr Control kControlHi{0.5, kMaxSteerRate};
  static constexpr State kNormScale{25.0, 35.0, kPi, 1.0, kMaxSteer};

  static constexpr std::array<double, 3> kWorkspaceLo{-25.0, -35.0, 0.0};
  static constexpr std::array<double, 3> kWorkspaceHi{25.0, 35.0, 0.0};
  static constexpr std::array<int, 3> kVoxelCells{32, 32, 1};

  // SST: edges of 0.1–2 s (the dynamics change slowly: φ needs 15 s end to end).
  static constexpr int kSstMinSteps = 10, kSstMaxSteps = 200;
  static constexpr double kSstDeltaNear = 0.6, kSstDeltaDrain = 0.2;

  static constexpr double kLength = 2.0, kWidth = 1.0;

  static void derivative(const State& x, const Control& u, State& dx) {
    dx[0] = x[3] * std::cos(x[2]);
    dx[1] = x[3] * std::sin(x[2]);
    dx[2] = x[3] * kMass / kAxleDistance * std::tan(x[4]);
    dx[3] = u[0];
    dx[4] = u[1];
  }

  // Position is not clipped (outside is invalid); heading wrapped once; v and φ held at their
  // bounds (OMPL.app's post-propagation enforces the state space's bounds).
  static void enforce_bounds(State& x) {
    x[2] = wrap_angle_once(x[2]);
    for (int i : {3, 4}) x[i] = clip(x[i], kStateLo[i], kStateHi[i]);
  }

  static void project(State& x) {
    for (int i : {0, 1, 3, 4}) x[i] = clip(x[i], kStateLo[i], kStateHi[i]);
    x[2] = wrap_angle(x[2]);
  }

  static bool in_bounds(const State& x) {
    for (int i = 0; i < kStateDim; ++i)
      if (!(x[i] >= kStateLo[i] && x[i] <= kStateHi[i])) return false;
    return true;
  }

  // Corners of the body rectangle, counter-clockwise from front-left.
  static std::array<std::array<double, 2>, 4> corners(const State& x) {
    const double ax = std::cos(x[2]), ay = std::sin(x[2]);  // heading
    const double px = -ay, py = ax;                         // across
    const double hl = kLength / 2, hw = kWidth / 2;
    return {{{x[0] + hl * ax + hw * px, x[1] + hl * ay + hw * py},
             {x[0] - hl * ax + hw * px, x[1] - hl * ay + hw * py},
             {x[0] - hl * ax - hw * px, x[1] - hl * ay - hw * py},
             {x[0] + hl * ax - hw * px, x[1] + hl * ay - hw * py}}};
  }

  static bool collides(const State& x, const World& w) {
    const double ax = std::cos(x[2]), ay = std::sin(x[2]);
    for (const Box& b : w.boxes)
      if (oriented_rect_hits_rect(x[0], x[1], ax, ay, kLength / 2, kWidth / 2, b)) return true;
    return false;
  }

  // OMPL.app's compound metric: SE2 (position, plus the heading at 0.5) at weight 1, (v, φ) at
  // weight 0.3.
  static double distance(const State& a, const State& b) {
    const double dx = a[0] - b[0], dy = a[1] - b[1];
    const double dv = a[3] - b[3], dphi = a[4] - b[4];
    return std::sqrt(dx * dx + dy * dy) + 0.5 * angle_distance(a[2], b[2]) +
           0.3 * std::sqrt(dv * dv + dphi * dphi);
  }
  // distance() is at least the position distance (system.hpp, kDistanceBoundDims).
  static constexpr int kDistanceBoundDims = 2;

  // Nearest-neighbour embedding, a lower bound of distance(): the Euclidean norm of the three
  // terms is at most their sum, and the heading's chord at most its arc.
  static constexpr int kEmbedDim = 6;
  static void embed(const State& x, double* e) {
    e[0] = x[0];
    e[1] = x[1];
    e[2] = 0.5 * std::cos(x[2]);
    e[3] = 0.5 * std::sin(x[2]);
    e[4] = 0.3 * x[3];
    e[5] = 0.3 * x[4];
  }

  static State sample_state(Rng& r) {
    return {r.uniform(-25.0, 25.0), r.uniform(-35.0, 35.0), r.uniform(-kPi, kPi),
            r.uniform(-1.0, 1.0), r.uniform(-kMaxSteer, kMaxSteer)};
  }

  // ---- World, problem and expert rules (docs/SYSTEMS.md, Worlds and Planning problems) ----
  // The car's: five 8 × 8 obstacles in x ∈ [−21, 21], y ∈ [−31, 31], at least 16 apart.
  static constexpr double kObstacleWidth = 8.0;
  static constexpr bool kStandardWorldsFromOriginalStudy = false;
  static std::vector<ObstacleCenter> sample_obstacles(Rng& r) {
    return draw_spaced_obstacles(5, 16.0, kName, [&](int, ObstacleCenter& c) {
      c = {r.uniform(-21.0, 21.0), r.uniform(-31.0, 31.0), 0};
      return true;
    });
  }
  // The least start–goal separation the problem rule below asks for, in its own distance.
  static constexpr double kMinStartGoalSeparation = 27.5;
  // The car's rule, at rest: start and goal poses uniform, more than 27.5 apart, v = φ = 0.
  static bool sample_problem(Rng& r, State& start, State& goal) {
    start = {r.uniform(-25.0, 25.0), r.uniform(-35.0, 35.0), r.uniform(-kPi, kPi), 0, 0};
    goal = {r.uniform(-25.0, 25.0), r.uniform(-35.0, 35.0), r.uniform(-kPi, kPi), 0, 0};
    return std::hypot(start[0] - goal[0], start[1] - goal[1]) > kMinStartGoalSeparation;
  }
  static constexpr std::int64_t kExpertIterations = 500000;
  // Tables and pictures call it "dynamic car"; its benchmark (BenchmarkProtocol): the car's
  // limits. It was not in the original study.
  static constexpr const char* kLabel = "dynamic car";
  static constexpr BenchmarkProtocol kBenchmark{.path_limit_s = 100};

  // Its networks (docs/NETWORKS.md): the car's encoder and generator, and its pairs' intervals.
  static constexpr const char* kNetworkArchitecture = R"json(
          {"encoder": {"convs": [{"out": 7, "kernel": 6, "stride": 2}], "fc": [64, 32]},
           "generator": {"type": "mlp", "hidden": [512, 256, 128, 64], "activation": "prelu",
                         "dropout": 0.5, "dropout_layers": [0, 1, 2]}})json";
  static constexpr double kGeneratorPairInterval = 1.0;
  static constexpr double kDiscriminatorPairInterval = 0.2;
  // A valid state to probe a model with: at the origin, at rest, heading along x.
  static State rest_state() { return {0, 0, 0, 0, 0}; }

  // ---- Drawing (systems/drawing.hpp) ----
  // The centre's path; the speed over time in the state panel; no scenery.
  static constexpr drawing::Style kDrawing{.state_x = {-1, 0, 1, "time (s)"},
                                           .state_y = {3, -1.0, 1.0, "speed v"},
                                           .state_title = "speed over time"};
  static drawing::Point path_point(const State& x) { return {x[0], x[1], 0}; }
  static int states_at_path_point(const State& g, double u, double v, std::array<int, 2>,
                                  std::array<State, 2>& out) {
    out[0] = {u, v, g[2], g[3], g[4]};
    return 1;
  }
  // The body, its front edge heavier.
  static std::vector<drawing::PoseMark> pose_marks(const State& x) {
    return drawing::vehicle_body(corners(x));
  }
  static std::vector<drawing::SceneryMark> scenery() { return {}; }
};

}  // namespace mpcmpnet
