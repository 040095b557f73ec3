#pragma once
// Acrobot (docs/SYSTEMS.md, Acrobot): two-link underactuated pendulum, torque at the elbow only.
// Everything about the system lives here: state layout, bounds, dynamics, geometry, metric,
// normalisation and SST defaults. Algorithms are templates over this struct.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "mpcmpnet/core/math.hpp"
#include "mpcmpnet/core/rng.hpp"
#include "mpcmpnet/core/simd.hpp"
#include "mpcmpnet/core/trig.hpp"
#include "mpcmpnet/systems/benchmark.hpp"
#include "mpcmpnet/systems/drawing.hpp"
#include "mpcmpnet/world/collision.hpp"
#include "mpcmpnet/world/rules.hpp"

namespace mpcmpnet {

struct Acrobot {
  static constexpr const char* kName = "acrobot";
  static constexpr int kStateDim = 4;    // (θ1, θ2, ω1, ω2)
  static constexpr int kControlDim = 1;  // elbow torque τ
  static constexpr int kWorkspaceDim = 2;
  using State = std::array<double, kStateDim>;
  using Control = std::array<double, kControlDim>;

  static constexpr double kDt = 0.02;
  static constexpr double kGoalRadius = 2.0;
  static constexpr State kStateLo{-kPi, -kPi, -6.0, -6.0};
  static constexpr State kStateHi{kPi, kPi, 6.0, 6.0};
  static constexpr std::array<bool, kStateDim> kIsAngle{true, true, false, false};
  static constexpr Control kControlLo{-4.0};
  static constexpr Control kControlHi{4.0};
  static constexpr State kNormScale{kPi, kPi, 6.0, 6.0};

  // Workspace drawn and voxelised (links are 20 long: the dynamics use l = 1, scaled by 20).
  static constexpr std::array<double, 3> kWorkspaceLo{-40.0, -40.0, 0.0};
  static constexpr std::array<double, 3> kWorkspaceHi{40.0, 40.0, 0.0};
  static constexpr std::array<int, 3> kVoxelCells{32, 32, 1};
  static constexpr double kLinkDrawLength = 20.0;

  // SST defaults (docs/SYSTEMS.md, SST defaults and the expert).
  static constexpr int kSstMinSteps = 5, kSstMaxSteps = 100;
  static constexpr double kSstDeltaNear = 1.0, kSstDeltaDrain = 0.5;

  static constexpr double m = 1.0, l = 1.0, lc = 0.5, I1 = 0.2, I2 = 1.0, g = 9.8, damping = 0.1;

  // The dynamics' angles q1 = θ1 − π/2 and q1 + q2, and q2 = θ2, with their sines and cosines.
  // The collision check takes the links from them too (sin θ1 = cos q1, −cos θ1 = sin q1), so
  // one integration step evaluates three sincos instead of five (system.hpp, HasStepCache).
  // From sincos_poly, not libm: its four-lane form is bit-identical (the lane step, below).
  struct StepCache {
    double c1, s1, c12, s12, c2, s2;
  };
  template <class T>
  static std::array<T, 6> angles_sincos(T th1, T th2) {
    const T q1 = th1 - kPi / 2, q12 = q1 + th2;
    const SinCos<T> a = sincos_poly(q1), b = sincos_poly(q12), c = sincos_poly(th2);
    return {a.cos, a.sin, b.cos, b.sin, c.cos, c.sin};
  }
  static StepCache step_cache(const State& x) {
    const auto t = angles_sincos(x[0], x[1]);
    return {t[0], t[1], t[2], t[3], t[4], t[5]};
  }

  // The angular accelerations (ω̇1, ω̇2): one expression for the scalar step (T = double) and
  // the lane step (T = simd::f64x4), so both round alike.
  template <class T>
  static void accelerations(T w1, T w2, T c1, T c12, T c2, T s2, T tau, T& a1, T& a2) {
    const T d11 = m * lc * lc + m * (l * l + lc * lc + 2 * l * lc * c2) + I1 + I2;
    constexpr double d22 = m * lc * lc + I2;
    const T d12 = m * (lc * lc + l * lc * c2) + I2;
    const T d21 = d12;
    const T cc1 = -m * l * lc * w2 * w2 * s2 - 2 * m * l * lc * w1 * w2 * s2;
    const T cc2 = m * l * lc * w1 * w1 * s2;
    const T g1 = (m * lc + m * l) * g * c1 + m * lc * g * c12;
    const T g2 = m * lc * g * c12;
    const T u1 = -damping * w1, u2 = tau - damping * w2;
    const T det = d11 * d22 - d12 * d21;
    a1 = (d22 * (u1 - cc1 - g1) - d12 * (u2 - cc2 - g2)) / det;
    a2 = (d11 * (u2 - cc2 - g2) - d21 * (u1 - cc1 - g1)) / det;
  }

  static void derivative(const State& x, const Control& u, State& dx) {
    derivative(x, step_cache(x), u, dx);
  }
  static void derivative(const State& x, const StepCache& sc, const Control& u, State& dx) {
    dx[0] = x[2];
    dx[1] = x[3];
    accelerations(x[2], x[3], sc.c1, sc.c12, sc.c2, sc.s2, u[0], dx[2], dx[3]);
  }

  // After every Euler step: wrap angles once, clip velocities.
  static void enforce_bounds(State& x) {
    x[0] = wrap_angle_once(x[0]);
    x[1] = wrap_angle_once(x[1]);
    x[2] = clip(x[2], kStateLo[2], kStateHi[2]);
    x[3] = clip(x[3], kStateLo[3], kStateHi[3]);
  }

  // Makes any finite vector a well-formed state (network outputs, interpolation).
  static void project(State& x) {
    x[0] = wrap_angle(x[0]);
    x[1] = wrap_angle(x[1]);
    x[2] = clip(x[2], kStateLo[2], kStateHi[2]);
    x[3] = clip(x[3], kStateLo[3], kStateHi[3]);
  }

  static bool in_bounds(const State& x) {
    for (int i = 0; i < kStateDim; ++i)
      if (!(x[i] >= kStateLo[i] && x[i] <= kStateHi[i])) return false;
    return true;
  }

  struct Joints {
    double bx, by, ex, ey, tx, ty;  // base, elbow, tip
  };
  static Joints joints(const State& x) {
    const double L = kLinkDrawLength;
    const double ex = L * std::sin(x[0]), ey = -L * std::cos(x[0]);
    return {0.0, 0.0, ex, ey, ex + L * std::sin(x[0] + x[1]), ey - L * std::cos(x[0] + x[1])};
  }

  // The links from the step cache: elbow L·(cos q1, sin q1), tip elbow + L·(cos q12, sin q12).
  // Equal to joints() up to rounding.
  static bool collides(const State&, const StepCache& c, const World& w) {
    const double L = kLinkDrawLength;
    const double ex = L * c.c1, ey = L * c.s1;
    const Joints j{0.0, 0.0, ex, ey, ex + L * c.c12, ey + L * c.s12};
    for (const Box& b : w.boxes)
      if (segment_hits_rect(j.bx, j.by, j.ex, j.ey, b) ||
          segment_hits_rect(j.ex, j.ey, j.tx, j.ty, b))
        return true;
    return false;
  }
  static bool collides(const State& x, const World& w) { return collides(x, step_cache(x), w); }

  // Lane kernel of the CEM rollouts (steer/cem.hpp): four states at once, x[d] holding
  // component d of each, with StepCache's six values as the lane cache (system.hpp,
  // HasLaneStepCache). The same IEEE operations in the same order as euler_step_valid<Acrobot>
  // (accelerations, enforce_bounds, in_bounds, the links' segment_hits_rect), so every lane is
  // bit-identical to the scalar step. Returns the lanes whose new state is valid.
  static constexpr int kLaneCacheDim = 6;
  static void lane_cache(const simd::f64x4* x, simd::f64x4* c) {
    const auto t = angles_sincos(x[0], x[1]);
    for (int i = 0; i < 6; ++i) c[i] = t[i];
  }
  static simd::mask4 step_valid_lanes(const simd::f64x4* x, const simd::f64x4* c,
                                      const simd::f64x4* u, double dt, std::span<const Box> boxes,
                                      simd::f64x4* next, simd::f64x4* c_next) {
    using V = simd::f64x4;
    V a1, a2;
    accelerations(x[2], x[3], c[0], c[2], c[4], c[5], u[0], a1, a2);
    next[0] = wrap_angle_once(x[0] + dt * x[2]);
    next[1] = wrap_angle_once(x[1] + dt * x[3]);
    next[2] = x[2] + dt * a1;
    next[3] = x[3] + dt * a2;
    for (int i : {2, 3}) next[i] = clip(next[i], kStateLo[i], kStateHi[i]);  // enforce_bounds()
    const simd::mask4 ok = simd::in_box(next, kStateLo, kStateHi);
    lane_cache(next, c_next);
    // collides(): the links from the base to the elbow and on to the tip.
    constexpr double L = kLinkDrawLength;
    const V ex = L * c_next[0], ey = L * c_next[1];
    const V tx = ex + L * c_next[2], ty = ey + L * c_next[3], zero = simd::broadcast(0.0);
    simd::mask4 hit{};
    for (const Box& b : boxes)
      hit |= segment_hits_rect_lanes(zero, zero, ex, ey, b) |
             segment_hits_rect_lanes(ex, ey, tx, ty, b);
    return ok & ~hit;
  }
  // Whether the links can touch box b: they stay within 2·L of the base at the origin whatever
  // the state. The margin covers rounding.
  static bool box_reachable(const State&, int, double, const Box& b) {
    const double reach = 2 * kLinkDrawLength * (1 + 1e-9) + 1e-6;
    for (int i = 0; i < 2; ++i)
      if (b.lo[i] > reach || b.hi[i] < -reach) return false;
    return true;
  }

  // Lanes whose tip may lie within r of g's (propagate_lanes' goal test). The tips come from
  // sincos_poly (≤ 2 ulp from libm) of q1 = θ1 − π/2 and q1 + θ2, as in the lane step, where
  // distance() takes libm's sin and cos of θ1 and θ1 + θ2: they differ by about 1e-13 at most
  // (links of 20), far inside the margin of 1e-6.
  static simd::mask4 maybe_within_lanes(const simd::f64x4* x, const State& g, double r) {
    using V = simd::f64x4;
    constexpr double L = kLinkDrawLength;
    const double gq1 = g[0] - kPi / 2;
    const SinCos<double> ga = sincos_poly(gq1), gb = sincos_poly(gq1 + g[1]);
    const V q1 = x[0] - kPi / 2;
    const SinCos<V> a = sincos_poly(q1), b = sincos_poly(q1 + x[1]);
    const V dx = L * (a.cos + b.cos) - L * (ga.cos + gb.cos);
    const V dy = L * (a.sin + b.sin) - L * (ga.sin + gb.sin);
    const double bound = r + 1e-6;
    return dx * dx + dy * dy <= bound * bound;
  }

  // The CEM rollouts without a pool run lock-step (system.hpp, kRolloutLockStep): the Tree's
  // rollouts are short, and the lock-step kernel is the faster one for them (bench_steer).
  static constexpr bool kRolloutLockStep = true;

  // Euclidean distance between the tips (velocities ignored). dx² + dy² (no hypot), as the
  // k-d tree sums it: the index's distance equals this one up to rounding.
  static double distance(const State& a, const State& b) {
    const Joints ja = joints(a), jb = joints(b);
    const double dx = ja.tx - jb.tx, dy = ja.ty - jb.ty;
    return std::sqrt(dx * dx + dy * dy);
  }

  // Nearest-neighbour embedding: Euclidean distance between embeddings is a lower bound of
  // distance(), here equal to it (the tip position), so the index takes its own distance and
  // never re-evaluates the links' trigonometry per candidate. The two can differ in the last
  // bits (the optimiser vectorises them differently), which only matters for exact ties.
  static constexpr int kEmbedDim = 2;
  static constexpr bool kEmbedDistanceIsExact = true;
  static void embed(const State& x, double* e) {
    const Joints j = joints(x);
    e[0] = j.tx;
    e[1] = j.ty;
  }

  static State sample_state(Rng& r) {
    return {r.uniform(-kPi, kPi), r.uniform(-kPi, kPi), r.uniform(-6.0, 6.0), r.uniform(-6.0, 6.0)};
  }

  // ---- World, problem and expert rules (docs/SYSTEMS.md, Worlds and Planning problems) ----
  // One obstacle per quadrant on the annulus of radius 24–30, at least 24 apart; ours: none may
  // touch the hanging pendulum (x = 0, y ∈ [−40, 0]), where every problem starts.
  static constexpr double kObstacleWidth = 6.0;
  static constexpr bool kStandardWorldsFromOriginalStudy = false;
  static std::vector<ObstacleCenter> sample_obstacles(Rng& r) {
    constexpr double signs[4][2] = {{1, 1}, {-1, 1}, {1, -1}, {-1, -1}};
    constexpr double half = kObstacleWidth / 2;
    return draw_spaced_obstacles(4, 24.0, kName, [&](int q, ObstacleCenter& c) {
      const double gx = r.normal(), gy = r.normal();
      const double n = std::hypot(gx, gy);
      if (n == 0) return false;
      const double dx = signs[q][0] * std::fabs(gx) / n, dy = signs[q][1] * std::fabs(gy) / n;
      double x, y;
      do {
        const double radius = 30.0 * r.uniform(0.8, 1.0);
        x = radius * dx;
        y = radius * dy;
      } while (!(std::max(std::fabs(x), std::fabs(y)) > 3.0));
      if (q == 1 && !(x <= -3.6)) return false;
      if (q == 2 && !(x >= 3.6)) return false;
      if (std::fabs(x) <= half && y - half <= 0.0 && y + half >= -40.0) return false;
      c = {x, y, 0};
      return true;
    });
  }
  // The least start–goal separation the problem rule below asks for, in its own distance.
  static constexpr double kMinStartGoalSeparation = 32.0;
  // Start hanging at rest; goal at rest with the tip above y = 20 (mirrored if below) and at
  // least 32 from the start's tip.
  static bool sample_problem(Rng& r, State& start, State& goal) {
    start = {0, 0, 0, 0};
    const double t1 = r.uniform(-kPi, kPi), t2 = r.uniform(-kPi, kPi);
    goal = {t1, t2, 0, 0};
    if (joints(goal).ty < 0) goal = {wrap_angle(kPi - t1), -t2, 0, 0};
    const auto jg = joints(goal), js = joints(start);
    return jg.ty > 20.0 && std::hypot(jg.tx - js.tx, jg.ty - js.ty) >= kMinStartGoalSeparation;
  }
  // The expert: SST iterations per problem (docs/DATA.md, cost versus budget).
  static constexpr std::int64_t kExpertIterations = 300000;
  // Tables and pictures call it "acrobot"; its benchmark (BenchmarkProtocol).
  static constexpr const char* kLabel = "acrobot";
  static constexpr BenchmarkProtocol kBenchmark{
      .study_table_column = 0,
      .study_times = {"5.09±6.87 (9.88±8.70)", "4.19±6.03 (6.13±7.90)", "28.32±20.53 (21.37±23.02)",
                      "8.14±10.37"}};

  // Its networks (docs/NETWORKS.md): the encoder and generator of the default architecture
  // (JSON; the discriminator is every system's, and `train --arch` merges on top) and the
  // training pairs' defaults: G's re-sampling interval in seconds (0 = the
  // expert's raw nodes) and D's interval. A state farther than kMinStartGoalSeparation from
  // a goal is a pair "unreachable from the goal".
  static constexpr const char* kNetworkArchitecture = R"json(
          {"encoder": {"convs": [{"out": 128, "kernel": 5, "stride": 2},
                                 {"out": 64, "kernel": 3, "stride": 1}],
                       "fc": [256, 32]},
           "generator": {"type": "residual", "hidden": [512, 256, 128, 32],
                         "activation": "leaky_relu", "dropout": 0.5,
                         "dropout_layers": [0, 1, 2, 3]}})json";
  static constexpr double kGeneratorPairInterval = 0.0;
  static constexpr double kDiscriminatorPairInterval = 0.2;
  // A valid state to probe a model with: hanging at rest.
  static State rest_state() { return {0, 0, 0, 0}; }

  // ---- Drawing (systems/drawing.hpp) ----
  // The tip's path; both joint angles in the state panel, on equal scales; the disc the links
  // reach and the base's mount under the pivot.
  static constexpr drawing::Style kDrawing{.path_name = "tip path",
                                           .state_x = {0, -kPi, kPi, "θ1 (rad)"},
                                           .state_y = {1, -kPi, kPi, "θ2 (rad)"},
                                           .state_title = "state space (θ1, θ2)",
                                           .state_equal_scales = true};
  static drawing::Point path_point(const State& x) {
    const Joints j = joints(x);
    return {j.tx, j.ty, 0};
  }
  // The states nearest g whose tip is at (u, v): with two equal links the tip at distance d from
  // the pivot puts the elbow half an angle acos(d / 2L) to either side of the tip's direction.
  static int states_at_path_point(const State& g, double u, double v, std::array<int, 2>,
                                  std::array<State, 2>& out) {
    const double L = kLinkDrawLength, d = std::hypot(u, v);
    if (d > 2 * L) return 0;
    const double phi = std::atan2(u, -v), a = std::acos(std::min(1.0, d / (2 * L)));
    out = {{{wrap_angle(phi - a), wrap_angle(2 * a), g[2], g[3]},
            {wrap_angle(phi + a), wrap_angle(-2 * a), g[2], g[3]}}};
    return 2;
  }
  static std::vector<drawing::PoseMark> pose_marks(const State& x) {
    using drawing::MarkKind;
    const Joints j = joints(x);
    return {{MarkKind::Polyline, {{j.bx, j.by, 0}, {j.ex, j.ey, 0}, {j.tx, j.ty, 0}}, 3.5},
            {MarkKind::Dot, {{j.ex, j.ey, 0}}, 2.6},
            {MarkKind::Dot, {{j.tx, j.ty, 0}}, 2.2}};
  }
  static std::vector<drawing::SceneryMark> scenery() {
    using drawing::SceneryKind;
    return {{.kind = SceneryKind::Circle,
             .pts = {{0, 0, 0}},
             .color = "#c8c8c8",
             .dash = "3 4",
             .size = 2 * kLinkDrawLength},
            {.kind = SceneryKind::Mount, .pts = {{0, 0, 0}}, .cls = "base"},
            {.kind = SceneryKind::Pivot,
             .pts = {{0, 0, 0}},
             .color = "#222222",
             .width = 1.8,
             .size = 4,
             .cls = "base",
             .on_top = true}};
  }
};

}  // namespace mpcmpnet
