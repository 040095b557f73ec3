#pragma once
// Quadrotor (docs/SYSTEMS.md, Quadrotor): the OMPL.app QuadrotorPlanning model. State
// (x, y, z, qx, qy, qz, qw, vx, vy, vz, wx, wy, wz); control (u0 thrust, u1..u3 angular accel).
#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "mpcmpnet/core/math.hpp"
#include "mpcmpnet/core/rng.hpp"
#include "mpcmpnet/core/simd.hpp"
#include "mpcmpnet/systems/benchmark.hpp"
#include "mpcmpnet/systems/drawing.hpp"
#include "mpcmpnet/world/collision.hpp"
#include "mpcmpnet/world/rules.hpp"

namespace mpcmpnet {

struct Quadrotor {
  static constexpr const char* kName = "quadrotor";
  static constexpr int kStateDim = 13;
  static constexpr int kControlDim = 4;
  static constexpr int kWorkspaceDim = 3;
  using State = std::array<double, kStateDim>;
  using Control = std::array<double, kControlDim>;

  static constexpr double kDt = 0.002;
  static constexpr double kGoalRadius = 2.0;
  static constexpr State kStateLo{-5, -5, -5, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1};
  static constexpr State kStateHi{5, 5, 5, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1};
  static constexpr std::array<bool, kStateDim> kIsAngle{};  // no wrapped scalars
  static constexpr Control kControlLo{-15.0, -1.0, -1.0, -1.0};
  static constexpr Control kControlHi{-5.0, 1.0, 1.0, 1.0};
  static constexpr State kNormScale{5, 5, 5, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1};
  static constexpr int kQuatOffset = 3;  // q = x[3..6], (qx, qy, qz, qw)

  static constexpr std::array<double, 3> kWorkspaceLo{-5.0, -5.0, -5.0};
  static constexpr std::array<double, 3> kWorkspaceHi{5.0, 5.0, 5.0};
  static constexpr std::array<int, 3> kVoxelCells{32, 32, 32};

  static constexpr int kSstMinSteps = 50, kSstMaxSteps = 500;
  static constexpr double kSstDeltaNear = 0.5, kSstDeltaDrain = 0.1;

  static constexpr double kInvMass = 1.0, kBeta = 1.0, kG = 9.81, kArm = 0.25;
  static constexpr double kQuatTolerance = 1e-6;  // |‖q‖ − 1| accepted for input states

  // f(x, u) for a double or for four lanes of simd::f64x4 (step_valid_lanes): one expression,
  // so both evaluate the same IEEE operations in the same order.
  template <class T>
  static void derivative_of(const T* x, const T* u, T* dx) {
    const T qx = x[3], qy = x[4], qz = x[5], qw = x[6];
    const T ox = 0.5 * x[10], oy = 0.5 * x[11], oz = 0.5 * x[12];
    const T delta = qx * ox + qy * oy + qz * oz;
    dx[0] = x[7];
    dx[1] = x[8];
    dx[2] = x[9];
    dx[3] = ox - delta * qx;
    dx[4] = oy - delta * qy;
    dx[5] = oz - delta * qz;
    dx[6] = -delta * qw;
    dx[7] = kInvMass * (-2.0 * u[0] * (qw * qy + qx * qz)) - kBeta * x[7];
    dx[8] = kInvMass * (-2.0 * u[0] * (qy * qz - qw * qx)) - kBeta * x[8];
    dx[9] = kInvMass * (-u[0] * (qw * qw - qx * qx - qy * qy + qz * qz)) - kBeta * x[9] - kG;
    dx[10] = u[1];
    dx[11] = u[2];
    dx[12] = u[3];
  }
  static void derivative(const State& x, const Control& u, State& dx) {
    derivative_of(x.data(), u.data(), dx.data());
  }

  static void normalize_quaternion(State& x) {
    const double n = std::sqrt(x[3] * x[3] + x[4] * x[4] + x[5] * x[5] + x[6] * x[6]);
    if (n > 0) {
      for (int i = 3; i < 7; ++i) x[i] /= n;
    } else {
      x[3] = x[4] = x[5] = 0.0;
      x[6] = 1.0;
    }
  }

  // Position not clipped (outside invalid); quaternion renormalised; velocities clipped.
  static void enforce_bounds(State& x) {
    normalize_quaternion(x);
    for (int i = 7; i < 13; ++i) x[i] = clip(x[i], -1.0, 1.0);
  }

  static void project(State& x) {
    for (int i = 0; i < 3; ++i) x[i] = clip(x[i], -5.0, 5.0);
    enforce_bounds(x);
  }

  static bool in_bounds(const State& x) {
    for (int i = 0; i < kStateDim; ++i)
      if (!(x[i] >= kStateLo[i] && x[i] <= kStateHi[i])) return false;
    const double n2 = x[3] * x[3] + x[4] * x[4] + x[5] * x[5] + x[6] * x[6];
    return std::fabs(std::sqrt(n2) - 1.0) <= kQuatTolerance;
  }

  // Columns 0 and 1 of R(q) (body x and y axes in the world); column 2 is the thrust direction
  // of the dynamics, (2(qx qz + qw qy), 2(qy qz − qw qx), qw² − qx² − qy² + qz²).
  template <class T>
  static void body_axes_of(const T* x, T c0[3], T c1[3]) {
    const T qx = x[3], qy = x[4], qz = x[5], qw = x[6];
    c0[0] = 1.0 - 2.0 * (qy * qy + qz * qz);
    c0[1] = 2.0 * (qx * qy + qz * qw);
    c0[2] = 2.0 * (qx * qz - qy * qw);
    c1[0] = 2.0 * (qx * qy - qz * qw);
    c1[1] = 1.0 - 2.0 * (qx * qx + qz * qz);
    c1[2] = 2.0 * (qy * qz + qx * qw);
  }
  static void body_axes(const State& x, double c0[3], double c1[3]) {
    body_axes_of(x.data(), c0, c1);
  }

  // World positions of the four arm tips p + R(q)·b, b = (±0.25, 0, 0), (0, ±0.25, 0).
  static std::array<std::array<double, 3>, 4> arm_tips(const State& x) {
    double c0[3], c1[3];
    body_axes(x, c0, c1);
    std::array<std::array<double, 3>, 4> t{};
    for (int i = 0; i < 3; ++i) {
      t[0][i] = x[i] + kArm * c0[i];
      t[1][i] = x[i] - kArm * c0[i];
      t[2][i] = x[i] + kArm * c1[i];
      t[3][i] = x[i] - kArm * c1[i];
    }
    return t;
  }

  // Axis-aligned box around the four tips vs the obstacle cubes.
  static bool collides(const State& x, const World& w) {
    double c0[3], c1[3];
    body_axes(x, c0, c1);
    Box body;
    for (int i = 0; i < 3; ++i) {
      const double h = kArm * std::max(std::fabs(c0[i]), std::fabs(c1[i]));
      body.lo[i] = x[i] - h;
      body.hi[i] = x[i] + h;
    }
    for (const Box& b : w.boxes)
      if (boxes_overlap(body, b)) return true;
    return false;
  }

  // Lane kernel of the CEM rollouts (steer/cem.hpp): four states at once, x[d] holding
  // component d of each. One Euler step per lane with bounds enforced and validity checked, as
  // euler_step_valid<Quadrotor> does: the same elementwise IEEE operations in the same order
  // (derivative_of and body_axes_of are shared; sqrt and division are exact), so every lane is
  // bit-identical to the scalar step. Returns the lanes whose new state is valid; `next` holds
  // the new states (meaningful where valid).
  // `boxes`: the obstacles to test, at least those box_reachable() keeps.
  static simd::mask4 step_valid_lanes(const simd::f64x4* x, const simd::f64x4* u, double dt,
                                      std::span<const Box> boxes, simd::f64x4* next) {
    using V = simd::f64x4;
    V dx[kStateDim];
    derivative_of(x, u, dx);
    for (int i = 0; i < kStateDim; ++i) next[i] = x[i] + dt * dx[i];
    // enforce_bounds()
    const V n =
        simd::sqrt(next[3] * next[3] + next[4] * next[4] + next[5] * next[5] + next[6] * next[6]);
    const simd::mask4 nonzero = n > 0.0;
    for (int i = 3; i < 7; ++i)
      next[i] = simd::select(nonzero, next[i] / n, simd::broadcast(i == 6 ? 1.0 : 0.0));
    for (int i = 7; i < 13; ++i) next[i] = clip(next[i], -1.0, 1.0);
    // in_bounds()
    simd::mask4 ok = simd::in_box(next, kStateLo, kStateHi);
    const V n2 = next[3] * next[3] + next[4] * next[4] + next[5] * next[5] + next[6] * next[6];
    ok &= simd::abs(simd::sqrt(n2) - 1.0) <= kQuatTolerance;
    // collides(): the axis-aligned box around the arms vs every obstacle.
    V c0[3], c1[3], lo[3], hi[3];
    body_axes_of(next, c0, c1);
    for (int i = 0; i < 3; ++i) {
      const V h = kArm * simd::max(simd::abs(c0[i]), simd::abs(c1[i]));
      lo[i] = next[i] - h;
      hi[i] = next[i] + h;
    }
    simd::mask4 hit{};
    for (const Box& b : boxes)
      hit |= (lo[0] <= b.hi[0]) & (b.lo[0] <= hi[0]) & (lo[1] <= b.hi[1]) & (b.lo[1] <= hi[1]) &
             (lo[2] <= b.hi[2]) & (b.lo[2] <= hi[2]);
    return ok & ~hit;
  }

  // The lane kernels' obstacle window (propagate_lanes.hpp, LaneObstacles): at |v| ≤ 1 the
  // quadrotor moves 0.13 in 64 steps, and updating the window every 8 steps cost more than the
  // boxes it left out saved.
  static constexpr int kLaneObstacleWindow = 64;
  // Whether the arms can touch box b within `steps` steps from x: every step moves each
  // position coordinate by dt·v with |v| ≤ max(1, |v(x)|) (velocities are clipped to [−1, 1]
  // after each step), and the arms reach kArm from the centre. The margin covers rounding.
  static bool box_reachable(const State& x, int steps, double dt, const Box& b) {
    for (int i = 0; i < 3; ++i) {
      const double reach =
          steps * dt * std::max(1.0, std::fabs(x[7 + i])) + kArm * (1 + 1e-9) + 1e-6;
      if (b.lo[i] > x[i] + reach || b.hi[i] < x[i] - reach) return false;
    }
    return true;
  }

  static double distance(const State& a, const State& b) {
    double dp = 0, dv = 0;
    for (int i = 0; i < 3; ++i) dp += (a[i] - b[i]) * (a[i] - b[i]);
    for (int i = 7; i < 13; ++i) dv += (a[i] - b[i]) * (a[i] - b[i]);
    double dot = std::fabs(a[3] * b[3] + a[4] * b[4] + a[5] * b[5] + a[6] * b[6]);
    const double dq = dot > 1.0 - 1e-9 ? 0.0 : std::acos(dot);
    return std::sqrt(dp) + dq + 0.3 * std::sqrt(dv);
  }

  // distance() is at least the position distance (system.hpp, kDistanceBoundDims).
  static constexpr int kDistanceBoundDims = 3;

  // Lanes whose state may lie within r of g (propagate_lanes' goal test): distance() is at
  // least the position distance.
  static simd::mask4 maybe_within_lanes(const simd::f64x4* x, const State& g, double r) {
    simd::f64x4 dp{};
    for (int i = 0; i < 3; ++i) dp += (x[i] - g[i]) * (x[i] - g[i]);
    return dp <= r * r * (1 + 1e-9);
  }

  // Nearest-neighbour embedding, a lower bound of distance(): the position alone, as ‖Δp‖ is
  // one of the three non-negative terms. A k-d tree is only effective when n ≫ 2^dim; the
  // earlier 19-D embedding (p, q·qᵀ, 0.3·v, 0.3·ω) degenerated to a near-linear scan at SST's
  // tree sizes. With 3-D the tree prunes well and distance_within() rejects the rest cheaply:
  // same trees, 4–7× faster SST at 160 000 iterations (docs/DATA.md).
  static constexpr int kEmbedDim = 3;
  static void embed(const State& x, double* e) {
    for (int i = 0; i < 3; ++i) e[i] = x[i];
  }

  // distance(a, b) when it is ≤ bound, else any value > bound: skips the acos once the
  // cheaper terms already exceed the bound (nearest-neighbour scans).
  static double distance_within(const State& a, const State& b, double bound) {
    double dp = 0, dv = 0;
    for (int i = 0; i < 3; ++i) dp += (a[i] - b[i]) * (a[i] - b[i]);
    for (int i = 7; i < 13; ++i) dv += (a[i] - b[i]) * (a[i] - b[i]);
    const double pos = std::sqrt(dp), vel = 0.3 * std::sqrt(dv);
    if (pos + vel > bound) return pos + vel;
    double dot = std::fabs(a[3] * b[3] + a[4] * b[4] + a[5] * b[5] + a[6] * b[6]);
    const double dq = dot > 1.0 - 1e-9 ? 0.0 : std::acos(dot);
    return pos + dq + vel;  // the same operations, in the same order, as distance()
  }

  // Uniform position/velocities; quaternion uniform on SO(3) (Shoemake's method).
  static State sample_state(Rng& r) {
    State x{};
    for (int i = 0; i < 3; ++i) x[i] = r.uniform(-5.0, 5.0);
    const double u1 = r.uniform01(), u2 = r.uniform01(), u3 = r.uniform01();
    const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
    x[3] = a * std::sin(2 * kPi * u2);
    x[4] = a * std::cos(2 * kPi * u2);
    x[5] = b * std::sin(2 * kPi * u3);
    x[6] = b * std::cos(2 * kPi * u3);
    for (int i = 7; i < 13; ++i) x[i] = r.uniform(-1.0, 1.0);
    return x;
  }

  // ---- World, problem and expert rules (docs/SYSTEMS.md, Worlds and Planning problems) ----
  // Ten unit cubes, centres ~ U([−5, 5]³), at least 1.5 apart. The standard worlds are the
  // original study's (embedded from data/worlds/quadrotor_source.json); the held-out ones follow
  // this rule.
  static constexpr double kObstacleWidth = 1.0;
  static constexpr bool kStandardWorldsFromOriginalStudy = true;
  static std::vector<ObstacleCenter> sample_obstacles(Rng& r) {
    return draw_spaced_obstacles(10, 1.5, kName, [&](int, ObstacleCenter& c) {
      c = {r.uniform(-5.0, 5.0), r.uniform(-5.0, 5.0), r.uniform(-5.0, 5.0)};
      return true;
    });
  }
  // The least start–goal separation the problem rule below asks for, in its own distance.
  static constexpr double kMinStartGoalSeparation = 3.0;
  // Start and goal at rest and level (identity attitude), positions ~ U([−5, 5]³), more than 3
  // apart in the horizontal plane.
  static bool sample_problem(Rng& r, State& start, State& goal) {
    start = goal = rest_state();
    for (int i = 0; i < 3; ++i) start[i] = r.uniform(-5.0, 5.0);
    for (int i = 0; i < 3; ++i) goal[i] = r.uniform(-5.0, 5.0);
    return std::hypot(start[0] - goal[0], start[1] - goal[1]) > kMinStartGoalSeparation;
  }
  // 160 000: 4–7× cheaper than 640 000 at 1.09× its cost (docs/DATA.md).
  static constexpr std::int64_t kExpertIterations = 160000;
  // Tables and pictures call it "quadrotor"; its benchmark (BenchmarkProtocol). The study ran its
  // SST to 1.4 × the expert; the held-out suite runs 5 problems per world, since the search
  // baselines reach 1.2 × within 10 s on few and so run to the limit.
  static constexpr const char* kLabel = "quadrotor";
  static constexpr BenchmarkProtocol kBenchmark{
      .sst_limit_s = 500,
      .path_limit_s = 500,
      .reference_factor = 1.4,
      .study_table_column = 2,
      .family_problems_per_world = 5,
      .study_times = {"0.46±2.12 (0.41±1.12)", "2.26±3.26 (1.78±2.45)",
                      "143.69±143.43 (251.03±197.83)", "0.81±4.11"}};

  // Its networks (docs/NETWORKS.md): the encoder and generator of the default architecture
  // (JSON; the discriminator is every system's, and `train --arch` merges on top) and the
  // training pairs' defaults: G's re-sampling interval in seconds (0 = the
  // expert's raw nodes) and D's interval. A state farther than kMinStartGoalSeparation from
  // a goal is a pair "unreachable from the goal".
  static constexpr const char* kNetworkArchitecture = R"json(
          {"encoder": {"convs": [{"out": 32, "kernel": 3, "stride": 1},
                                 {"out": 128, "kernel": 3, "stride": 1}],
                       "fc": [64, 64]},
           "generator": {"type": "mlp", "hidden": [1024, 512, 256, 128, 64, 32],
                         "activation": "prelu", "dropout": 0.5, "dropout_layers": [0, 4]}})json";
  static constexpr double kGeneratorPairInterval = 0.0;
  static constexpr double kDiscriminatorPairInterval = 0.1;
  // A valid state to probe a model with: at the origin, level (identity attitude), at rest.
  static State rest_state() {
    State x{};
    x[6] = 1.0;  // qw
    return x;
  }

  // ---- Drawing (systems/drawing.hpp) ----
  // The centre's path (two projections and a 3-D view); the height over time in the state
  // panel; no scenery.
  static constexpr drawing::Style kDrawing{.state_x = {-1, 0, 1, "time (s)"},
                                           .state_y = {2, kStateLo[2], kStateHi[2], "height z"},
                                           .state_title = "height over time"};
  static drawing::Point path_point(const State& x) { return {x[0], x[1], x[2]}; }
  static int states_at_path_point(const State& g, double u, double v, std::array<int, 2> dims,
                                  std::array<State, 2>& out) {
    out[0] = g;
    out[0][dims[0]] = u;
    out[0][dims[1]] = v;
    return 1;
  }
  // The two arms and their tips.
  static std::vector<drawing::PoseMark> pose_marks(const State& x) {
    using drawing::MarkKind;
    const auto t = arm_tips(x);
    return {{MarkKind::Line, {t[0], t[1]}, 2.2}, {MarkKind::Line, {t[2], t[3]}, 2.2},
            {MarkKind::Dot, {t[0]}, 1.8},        {MarkKind::Dot, {t[1]}, 1.8},
            {MarkKind::Dot, {t[2]}, 1.8},        {MarkKind::Dot, {t[3]}, 1.8}};
  }
  static std::vector<drawing::SceneryMark> scenery() { return {}; }
};

}  // namespace mpcmpnet
