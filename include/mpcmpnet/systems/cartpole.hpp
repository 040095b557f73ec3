#pragma once
// Cart-pole (docs/SYSTEMS.md, Cart-pole): a cart on a track, pole hanging at θ = 0, force on
// the cart.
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

struct CartPole {
  static constexpr const char* kName = "cartpole";
  static constexpr int kStateDim = 4;    // (x, v, θ, ω)
  static constexpr int kControlDim = 1;  // force a
  static constexpr int kWorkspaceDim = 2;
  using State = std::array<double, kStateDim>;
  using Control = std::array<double, kControlDim>;

  static constexpr double kDt = 0.002;
  static constexpr double kGoalRadius = 1.5;
  static constexpr State kStateLo{-30.0, -40.0, -kPi, -2.0};
  static constexpr State kStateHi{30.0, 40.0, kPi, 2.0};
  static constexpr std::array<bool, kStateDim> kIsAngle{false, false, true, false};
  static constexpr Control kControlLo{-300.0};
  static constexpr Control kControlHi{300.0};
  static constexpr State kNormScale{30.0, 40.0, kPi, 2.0};

  static constexpr std::array<double, 3> kWorkspaceLo{-32.5, -6.0, 0.0};
  static constexpr std::array<double, 3> kWorkspaceHi{32.5, 6.0, 0.0};
  static constexpr std::array<int, 3> kVoxelCells{32, 32, 1};

  static constexpr int kSstMinSteps = 10, kSstMaxSteps = 200;
  static constexpr double kSstDeltaNear = 2.0, kSstDeltaDrain = 1.2;

  static constexpr double I = 10.0, L = 2.5, M = 10.0, m = 5.0, g = 9.8, H = 0.5;

  // sin θ and cos θ, shared by the dynamics and the pole's geometry (system.hpp, HasStepCache).
  struct StepCache {
    double sin_th, cos_th;
  };
  // From sincos_poly, not libm: its four-lane form is bit-identical (the lane step, below).
  static StepCache step_cache(const State& x) {
    const SinCos<double> t = sincos_poly(x[2]);
    return {t.sin, t.cos};
  }

  static void derivative(const State& x, const Control& u, State& dx) {
    derivative(x, step_cache(x), u, dx);
  }
  static void derivative(const State& x, const StepCache& sc, const Control& u, State& dx) {
    const double s = sc.sin_th, c = sc.cos_th, w = x[3];
    const double D = (M + m) * (I + m * L * L) - m * m * L * L * c * c;
    const double f = u[0] + m * L * w * w * s;
    dx[0] = x[1];
    dx[1] = ((I + m * L * L) * f + m * m * L * L * g * s * c) / D;
    dx[2] = w;
    dx[3] = (-m * L * c * f - (M + m) * m * g * L * s) / D;
  }

  // x is not clipped (leaving the track is invalid); v, ω clipped; θ wrapped once.
  static void enforce_bounds(State& x) {
    x[1] = clip(x[1], kStateLo[1], kStateHi[1]);
    x[2] = wrap_angle_once(x[2]);
    x[3] = clip(x[3], kStateLo[3], kStateHi[3]);
  }

  static void project(State& x) {
    x[0] = clip(x[0], kStateLo[0], kStateHi[0]);
    x[1] = clip(x[1], kStateLo[1], kStateHi[1]);
    x[2] = wrap_angle(x[2]);
    x[3] = clip(x[3], kStateLo[3], kStateHi[3]);
  }

  static bool in_bounds(const State& x) {
    for (int i = 0; i < kStateDim; ++i)
      if (!(x[i] >= kStateLo[i] && x[i] <= kStateHi[i])) return false;
    return true;
  }

  struct Pole {
    double px, py, ex, ey;  // pivot and free end
  };
  static Pole pole(const State& x, const StepCache& c) {
    return {x[0], H, x[0] + L * c.sin_th, H - L * c.cos_th};
  }
  static Pole pole(const State& x) { return pole(x, step_cache(x)); }

  // Only the pole collides; the cart has no extent.
  static bool collides(const State& x, const StepCache& c, const World& w) {
    const Pole p = pole(x, c);
    return segment_hits_any(p.px, p.py, p.ex, p.ey, w);
  }
  static bool collides(const State& x, const World& w) { return collides(x, step_cache(x), w); }

  // Lane kernel of the CEM rollouts (steer/cem.hpp): four states at once, x[d] holding
  // component d of each, with sin θ and cos θ as the lane cache (system.hpp,
  // HasLaneStepCache). The same IEEE operations in the same order as euler_step_valid<CartPole>
  // (derivative, enforce_bounds, in_bounds, segment_hits_rect), so every lane is bit-identical
  // to the scalar step. Returns the lanes whose new state is valid. `boxes`: at least the
  // obstacles box_reachable() keeps.
  static constexpr int kLaneCacheDim = 2;
  static void lane_cache(const simd::f64x4* x, simd::f64x4* c) {
    const SinCos<simd::f64x4> t = sincos_poly(x[2]);
    c[0] = t.sin;
    c[1] = t.cos;
  }
  static simd::mask4 step_valid_lanes(const simd::f64x4* x, const simd::f64x4* cache,
                                      const simd::f64x4* u, double dt, std::span<const Box> boxes,
                                      simd::f64x4* next, simd::f64x4* c_next) {
    using V = simd::f64x4;
    const V s = cache[0], c = cache[1], w = x[3];
    const V D = (M + m) * (I + m * L * L) - m * m * L * L * c * c;
    const V f = u[0] + m * L * w * w * s;
    next[0] = x[0] + dt * x[1];
    next[1] = x[1] + dt * (((I + m * L * L) * f + m * m * L * L * g * s * c) / D);
    next[2] = x[2] + dt * w;
    next[3] = x[3] + dt * ((-m * L * c * f - (M + m) * m * g * L * s) / D);
    // enforce_bounds()
    for (int i : {1, 3}) next[i] = clip(next[i], kStateLo[i], kStateHi[i]);
    next[2] = wrap_angle_once(next[2]);
    const simd::mask4 ok = simd::in_box(next, kStateLo, kStateHi);
    lane_cache(next, c_next);
    // collides(): the pole from (x, H) to its free end, segment_hits_rect per box.
    const V x0 = next[0], ex = next[0] + L * c_next[0], ey = H - L * c_next[1];
    const V y0 = simd::broadcast(H);
    simd::mask4 hit{};
    for (const Box& b : boxes) hit |= segment_hits_rect_lanes(x0, y0, ex, ey, b);
    return ok & ~hit;
  }
  // Whether the pole can touch box b within `steps` steps from x: the cart moves at most
  // dt·|v|max per step, and the pole reaches L from the pivot (x, H). The margin covers rounding.
  static bool box_reachable(const State& x, int steps, double dt, const Box& b) {
    const double pole = L * (1 + 1e-9) + 1e-6, reach = steps * dt * kStateHi[1] + pole;
    if (b.lo[0] > x[0] + reach || b.hi[0] < x[0] - reach) return false;
    return !(b.lo[1] > H + pole || b.hi[1] < H - pole);
  }

  static double distance(const State& a, const State& b) {
    const double dx = a[0] - b[0], dv = a[1] - b[1], dw = a[3] - b[3];
    const double dth = angle_distance(a[2], b[2]);
    return std::sqrt(dx * dx + dv * dv + dth * dth + dw * dw);
  }

  // Lanes whose state may lie within r of g (propagate_lanes' goal test): the terms of
  // distance() other than the angle's, summed in its order, are at most its rounded square.
  static simd::mask4 maybe_within_lanes(const simd::f64x4* x, const State& g, double r) {
    const simd::f64x4 dx = x[0] - g[0], dv = x[1] - g[1], dw = x[3] - g[3];
    return (dx * dx + dv * dv) + dw * dw <= r * r * (1 + 1e-9);
  }

  // Nearest-neighbour embedding, a lower bound of distance(): the angle as (cos θ, sin θ)
  // gives the chord 2·sin(|Δθ|/2) ≤ |Δθ|.
  static constexpr int kEmbedDim = 5;
  static void embed(const State& x, double* e) {
    e[0] = x[0];
    e[1] = x[1];
    e[2] = std::cos(x[2]);
    e[3] = std::sin(x[2]);
    e[4] = x[3];
  }

  static State sample_state(Rng& r) {
    return {r.uniform(-30.0, 30.0), r.uniform(-40.0, 40.0), r.uniform(-kPi, kPi),
            r.uniform(-2.0, 2.0)};
  }

  // ---- World, problem and expert rules (docs/SYSTEMS.md, Worlds and Planning problems) ----
  // Seven obstacles above or below the track at x ∈ [−17, 17], at least 4.8 apart.
  static constexpr double kObstacleWidth = 4.0;
  static constexpr bool kStandardWorldsFromOriginalStudy = false;
  static std::vector<ObstacleCenter> sample_obstacles(Rng& r) {
    return draw_spaced_obstacles(7, 4.8, kName, [&](int, ObstacleCenter& c) {
      const double y = r.coin() ? -2.75 : 3.75;
      c = {r.uniform(-17.0, 17.0), y, 0};
      return true;
    });
  }
  // The least start–goal separation the problem rule below asks for, in its own distance.
  static constexpr double kMinStartGoalSeparation = 24.0;
  // Start at rest with the pole at any angle; goal anywhere on the track, at least 24 away.
  static bool sample_problem(Rng& r, State& start, State& goal) {
    start = {r.uniform(-24.0, 24.0), 0.0, r.uniform(-kPi, kPi), 0.0};
    goal = {r.uniform(-24.0, 24.0), r.uniform(-40.0, 40.0), r.uniform(-kPi, kPi),
            r.uniform(-2.0, 2.0)};
    return std::fabs(start[0] - goal[0]) >= kMinStartGoalSeparation;
  }
  static constexpr std::int64_t kExpertIterations = 300000;
  // Tables and pictures call it "cart-pole"; its benchmark (BenchmarkProtocol).
  static constexpr const char* kLabel = "cart-pole";
  static constexpr BenchmarkProtocol kBenchmark{
      .study_table_column = 1,
      .study_times = {"4.74±7.37 (7.93±9.13)", "4.43±6.07 (4.36±5.55)", "14.99±14.29 (12.21±10.11)",
                      "5.43±8.59"}};

  // Its networks (docs/NETWORKS.md): the encoder and generator of the default architecture
  // (JSON; the discriminator is every system's, and `train --arch` merges on top) and the
  // training pairs' defaults: G's re-sampling interval in seconds (0 = the
  // expert's raw nodes) and D's interval. A state farther than kMinStartGoalSeparation from
  // a goal is a pair "unreachable from the goal".
  static constexpr const char* kNetworkArchitecture = R"json(
          {"encoder": {"convs": [{"out": 7, "kernel": 6, "stride": 2}], "fc": [64, 32]},
           "generator": {"type": "mlp", "hidden": [512, 256, 128, 64], "activation": "prelu",
                         "dropout": 0.5, "dropout_layers": [0, 1, 2]}})json";
  static constexpr double kGeneratorPairInterval = 0.4;
  static constexpr double kDiscriminatorPairInterval = 0.2;
  // A valid state to probe a model with: at the centre of the track, at rest.
  static State rest_state() { return {0, 0, 0, 0}; }

  // ---- Drawing (systems/drawing.hpp) ----
  // The pole tip's path; cart position and pole angle in the state panel; the track.
  static constexpr drawing::Style kDrawing{
      .path_name = "pole-tip path",
      .state_x = {0, kWorkspaceLo[0], kWorkspaceHi[0], "cart position x"},
      .state_y = {2, -kPi, kPi, "pole angle θ (rad)"},
      .state_title = "state space (x, θ)"};
  static drawing::Point path_point(const State& x) {
    const Pole p = pole(x);
    return {p.ex, p.ey, 0};
  }
  // The states nearest g whose pole tip is at (u, v): the free end is (x + L sin θ, H − L cos θ).
  static int states_at_path_point(const State& g, double u, double v, std::array<int, 2>,
                                  std::array<State, 2>& out) {
    const double c = (H - v) / L;
    if (std::fabs(c) > 1) return 0;
    const double th = std::acos(c);
    out = {{{u - L * std::sin(th), g[1], th, g[3]}, {u - L * std::sin(-th), g[1], -th, g[3]}}};
    return 2;
  }
  // The cart (drawn, though it does not collide) and the pole.
  static constexpr double kCartDrawHalfWidth = 1.0, kCartDrawHalfHeight = 0.4;
  static std::vector<drawing::PoseMark> pose_marks(const State& x) {
    using drawing::MarkKind;
    const Pole p = pole(x);
    return {{MarkKind::Box,
             {{p.px - kCartDrawHalfWidth, p.py - kCartDrawHalfHeight, 0},
              {p.px + kCartDrawHalfWidth, p.py + kCartDrawHalfHeight, 0}},
             1.2,
             0.35,
             -1},
            {MarkKind::Line, {{p.px, p.py, 0}, {p.ex, p.ey, 0}}, 3.0},
            {MarkKind::Dot, {{p.ex, p.ey, 0}}, 2.4}};
  }
  static std::vector<drawing::SceneryMark> scenery() {
    using drawing::SceneryKind;
    const double xl = kStateLo[0], xr = kStateHi[0];
    return {
        {.kind = SceneryKind::Line, .pts = {{xl, H, 0}, {xr, H, 0}}, .width = 1.5, .cls = "track"},
        {.kind = SceneryKind::Line,
         .pts = {{xl, H - 0.6, 0}, {xl, H + 0.6, 0}},
         .width = 2,
         .cls = "track"},
        {.kind = SceneryKind::Line,
         .pts = {{xr, H - 0.6, 0}, {xr, H + 0.6, 0}},
         .width = 2,
         .cls = "track"}};
  }
};

}  // namespace mpcmpnet
