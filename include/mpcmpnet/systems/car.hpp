#pragma once
// First-order car (docs/SYSTEMS.md, Car): unicycle kinematics, heading measured clockwise
// (ẏ = −v·sin θ).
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

struct Car {
  static constexpr const char* kName = "car";
  static constexpr int kStateDim = 3;    // (x, y, θ)
  static constexpr int kControlDim = 2;  // (v, ω)
  static constexpr int kWorkspaceDim = 2;
  using State = std::array<double, kStateDim>;
  using Control = std::array<double, kControlDim>;

  static constexpr double kDt = 0.002;
  static constexpr double kGoalRadius = 2.0;
  static constexpr State kStateLo{-25.0, -35.0, -kPi};
  static constexpr State kStateHi{25.0, 35.0, kPi};
  static constexpr std::array<bool, kStateDim> kIsAngle{false, false, true};
  static constexpr Control kControlLo{0.0, -0.5};
  static constexpr Control kControlHi{2.0, 0.5};
  static constexpr State kNormScale{25.0, 35.0, kPi};

  static constexpr std::array<double, 3> kWorkspaceLo{-25.0, -35.0, 0.0};
  static constexpr std::array<double, 3> kWorkspaceHi{25.0, 35.0, 0.0};
  static constexpr std::array<int, 3> kVoxelCells{32, 32, 1};

  static constexpr int kSstMinSteps = 20, kSstMaxSteps = 200;
  static constexpr double kSstDeltaNear = 0.6, kSstDeltaDrain = 0.2;

  static constexpr double kLength = 2.0, kWidth = 1.0;

  // cos θ and sin θ, shared by the dynamics and the collision check (system.hpp, HasStepCache).
  // From sincos_poly, not libm: its four-lane form is bit-identical, which gives the car a lane
  // step (below) for the CEM rollouts.
  struct StepCache {
    double cos_th, sin_th;
  };
  static StepCache step_cache(const State& x) {
    const SinCos<double> t = sincos_poly(x[2]);
    return {t.cos, t.sin};
  }

  static void derivative(const State&, const StepCache& c, const Control& u, State& dx) {
    dx[0] = u[0] * c.cos_th;
    dx[1] = -u[0] * c.sin_th;
    dx[2] = u[1];
  }
  static void derivative(const State& x, const Control& u, State& dx) {
    derivative(x, step_cache(x), u, dx);
  }

  // Position is not clipped (outside is invalid); heading wrapped once.
  static void enforce_bounds(State& x) { x[2] = wrap_angle_once(x[2]); }

  static void project(State& x) {
    x[0] = clip(x[0], kStateLo[0], kStateHi[0]);
    x[1] = clip(x[1], kStateLo[1], kStateHi[1]);
    x[2] = wrap_angle(x[2]);
  }

  static bool in_bounds(const State& x) {
    for (int i = 0; i < kStateDim; ++i)
      if (!(x[i] >= kStateLo[i] && x[i] <= kStateHi[i])) return false;
    return true;
  }

  // Corners of the body rectangle, counter-clockwise from front-left.
  static std::array<std::array<double, 2>, 4> corners(const State& x) {
    const StepCache c = step_cache(x);
    const double ax = c.cos_th, ay = -c.sin_th;  // heading
    const double px = -ay, py = ax;              // across
    const double hl = kLength / 2, hw = kWidth / 2;
    return {{{x[0] + hl * ax + hw * px, x[1] + hl * ay + hw * py},
             {x[0] - hl * ax + hw * px, x[1] - hl * ay + hw * py},
             {x[0] - hl * ax - hw * px, x[1] - hl * ay - hw * py},
             {x[0] + hl * ax - hw * px, x[1] + hl * ay - hw * py}}};
  }

  static bool collides(const State& x, const StepCache& c, const World& w) {
    const double ax = c.cos_th, ay = -c.sin_th;
    for (const Box& b : w.boxes)
      if (oriented_rect_hits_rect(x[0], x[1], ax, ay, kLength / 2, kWidth / 2, b)) return true;
    return false;
  }
  static bool collides(const State& x, const World& w) { return collides(x, step_cache(x), w); }

  // Lane kernel of the CEM rollouts (steer/cem.hpp): four states at once, x[d] holding
  // component d of each; one Euler step per lane with the heading wrapped and validity checked,
  // the same IEEE operations in the same order as euler_step_valid<Car> (derivative,
  // wrap_angle_once, in_bounds, oriented_rect_hits_rect), so every lane is bit-identical to the
  // scalar step. Returns the lanes whose new state is valid. `boxes`: at least the obstacles
  // box_reachable() keeps. The cache is cos θ and sin θ of x (of next in c_next), as StepCache.
  static constexpr int kLaneCacheDim = 2;
  static void lane_cache(const simd::f64x4* x, simd::f64x4* c) {
    const SinCos<simd::f64x4> t = sincos_poly(x[2]);
    c[0] = t.cos;
    c[1] = t.sin;
  }
  static simd::mask4 step_valid_lanes(const simd::f64x4* x, const simd::f64x4* c,
                                      const simd::f64x4* u, double dt, std::span<const Box> boxes,
                                      simd::f64x4* next, simd::f64x4* c_next) {
    using V = simd::f64x4;
    next[0] = x[0] + dt * (u[0] * c[0]);
    next[1] = x[1] + dt * (-u[0] * c[1]);
    next[2] = x[2] + dt * u[1];
    next[2] = wrap_angle_once(next[2]);
    const simd::mask4 ok = simd::in_box(next, kStateLo, kStateHi);
    lane_cache(next, c_next);
    const V ax = c_next[0], ay = -c_next[1], px = -ay, py = ax;
    const V fax = simd::abs(ax), fay = simd::abs(ay), fpx = simd::abs(px), fpy = simd::abs(py);
    constexpr double hl = kLength / 2, hw = kWidth / 2;
    simd::mask4 hit{};
    for (const Box& b : boxes) {  // oriented_rect_hits_rect, its four tests and-ed
      const double bcx = 0.5 * (b.lo[0] + b.hi[0]), bcy = 0.5 * (b.lo[1] + b.hi[1]);
      const double bhx = 0.5 * (b.hi[0] - b.lo[0]), bhy = 0.5 * (b.hi[1] - b.lo[1]);
      const V dx = next[0] - bcx, dy = next[1] - bcy;
      hit |= ~(simd::abs(dx) > bhx + hl * fax + hw * fpx) &
             ~(simd::abs(dy) > bhy + hl * fay + hw * fpy) &
             ~(simd::abs(dx * ax + dy * ay) > hl + bhx * fax + bhy * fay) &
             ~(simd::abs(dx * px + dy * py) > hw + bhx * fpx + bhy * fpy);
    }
    return ok & ~hit;
  }
  // Whether the body can touch box b within `steps` steps from x: the centre moves at most
  // dt·v_max per step and the body reaches its half-diagonal from it. The margin covers rounding.
  static bool box_reachable(const State& x, int steps, double dt, const Box& b) {
    const double reach = steps * dt * kControlHi[0] +
                         std::sqrt(kLength * kLength + kWidth * kWidth) / 2 * (1 + 1e-9) + 1e-6;
    for (int i = 0; i < 2; ++i)
      if (b.lo[i] > x[i] + reach || b.hi[i] < x[i] - reach) return false;
    return true;
  }

  static double distance(const State& a, const State& b) {
    const double dx = a[0] - b[0], dy = a[1] - b[1], dth = angle_distance(a[2], b[2]);
    return std::sqrt(dx * dx + dy * dy + dth * dth);
  }

  // Lanes whose state may lie within r of g (propagate_lanes' goal test): the position terms
  // of distance() are at most its rounded square.
  static simd::mask4 maybe_within_lanes(const simd::f64x4* x, const State& g, double r) {
    const simd::f64x4 dx = x[0] - g[0], dy = x[1] - g[1];
    return dx * dx + dy * dy <= r * r * (1 + 1e-9);
  }

  // Nearest-neighbour embedding, a lower bound of distance() (chord for the heading).
  static constexpr int kEmbedDim = 4;
  static void embed(const State& x, double* e) {
    e[0] = x[0];
    e[1] = x[1];
    e[2] = std::cos(x[2]);
    e[3] = std::sin(x[2]);
  }

  static State sample_state(Rng& r) {
    return {r.uniform(-25.0, 25.0), r.uniform(-35.0, 35.0), r.uniform(-kPi, kPi)};
  }

  // ---- World, problem and expert rules (docs/SYSTEMS.md, Worlds and Planning problems) ----
  // Five 8 × 8 obstacles in x ∈ [−21, 21], y ∈ [−31, 31], at least 16 apart.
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
  // Start and goal uniform states more than 27.5 apart.
  static bool sample_problem(Rng& r, State& start, State& goal) {
    start = sample_state(r);
    goal = sample_state(r);
    return std::hypot(start[0] - goal[0], start[1] - goal[1]) > kMinStartGoalSeparation;
  }
  static constexpr std::int64_t kExpertIterations = 500000;
  // Tables and pictures call it "car"; its benchmark (BenchmarkProtocol). The study gave MP-Path
  // 100 s here.
  static constexpr const char* kLabel = "car";
  static constexpr BenchmarkProtocol kBenchmark{
      .path_limit_s = 100,
      .study_table_column = 3,
      .study_times = {"8.96±12.33 (19.10±21.25)", "7.51±8.72 (8.40±11.48)",
                      "41.69±70.31 (28.16±40.00)", "13.29±13.36"}};

  // Its networks (docs/NETWORKS.md): the encoder and generator of the default architecture
  // (JSON; the discriminator is every system's, and `train --arch` merges on top) and the
  // training pairs' defaults: G's re-sampling interval in seconds (0 = the
  // expert's raw nodes) and D's interval. A state farther than kMinStartGoalSeparation from
  // a goal is a pair "unreachable from the goal".
  static constexpr const char* kNetworkArchitecture = R"json(
          {"encoder": {"convs": [{"out": 7, "kernel": 6, "stride": 2}], "fc": [64, 32]},
           "generator": {"type": "mlp", "hidden": [512, 256, 128, 64], "activation": "prelu",
                         "dropout": 0.5, "dropout_layers": [0, 1, 2]}})json";
  static constexpr double kGeneratorPairInterval = 1.0;
  static constexpr double kDiscriminatorPairInterval = 0.2;
  // A valid state to probe a model with: at the origin, heading along x.
  static State rest_state() { return {0, 0, 0}; }

  // ---- Drawing (systems/drawing.hpp) ----
  // The centre's path; the heading over time in the state panel; no scenery.
  static constexpr drawing::Style kDrawing{.state_x = {-1, 0, 1, "time (s)"},
                                           .state_y = {2, -kPi, kPi, "heading θ (rad)"},
                                           .state_title = "heading over time"};
  static drawing::Point path_point(const State& x) { return {x[0], x[1], 0}; }
  static int states_at_path_point(const State& g, double u, double v, std::array<int, 2>,
                                  std::array<State, 2>& out) {
    out[0] = {u, v, g[2]};
    return 1;
  }
  // The body, its front edge heavier.
  static std::vector<drawing::PoseMark> pose_marks(const State& x) {
    return drawing::vehicle_body(corners(x));
  }
  static std::vector<drawing::SceneryMark> scenery() { return {}; }
};

}  // namespace mpcmpnet
