#pragma once
// Acrobot (SPEC §1.1): two-link underactuated pendulum, torque at the elbow only.
// Everything about the system lives here: state layout, bounds, dynamics, geometry, metric,
// normalisation and SST defaults. Algorithms are templates over this struct.
#include <array>
#include <cmath>

#include "mpcmpnet/core/math.hpp"
#include "mpcmpnet/core/rng.hpp"
#include "mpcmpnet/world/collision.hpp"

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

  // SST defaults (SPEC §4).
  static constexpr int kSstMinSteps = 5, kSstMaxSteps = 100;
  static constexpr double kSstDeltaNear = 1.0, kSstDeltaDrain = 0.5;

  static constexpr double m = 1.0, l = 1.0, lc = 0.5, I1 = 0.2, I2 = 1.0, g = 9.8, damping = 0.1;

  // The dynamics' angles q1 = θ1 − π/2 and q1 + q2, and q2 = θ2, with their sines and cosines.
  // The collision check takes the links from them too (sin θ1 = cos q1, −cos θ1 = sin q1), so
  // one integration step evaluates three sincos instead of five (system.hpp, HasStepCache).
  struct StepCache {
    double c1, s1, c12, s12, c2, s2;
  };
  static StepCache step_cache(const State& x) {
    const double q1 = x[0] - kPi / 2, q12 = q1 + x[1];
    return {std::cos(q1),  std::sin(q1),   std::cos(q12),
            std::sin(q12), std::cos(x[1]), std::sin(x[1])};
  }

  // The uncached calls evaluate only what they use (the OMPL baseline calls these).
  static void derivative(const State& x, const Control& u, State& dx) {
    const double q1 = x[0] - kPi / 2, q12 = q1 + x[1];
    const StepCache c{std::cos(q1), 0.0, std::cos(q12), 0.0, std::cos(x[1]), std::sin(x[1])};
    derivative(x, c, u, dx);
  }
  static void derivative(const State& x, const StepCache& sc, const Control& u, State& dx) {
    const double w1 = x[2], w2 = x[3];
    const double c2 = sc.c2, s2 = sc.s2;
    const double d11 = m * lc * lc + m * (l * l + lc * lc + 2 * l * lc * c2) + I1 + I2;
    const double d22 = m * lc * lc + I2;
    const double d12 = m * (lc * lc + l * lc * c2) + I2;
    const double d21 = d12;
    const double cc1 = -m * l * lc * w2 * w2 * s2 - 2 * m * l * lc * w1 * w2 * s2;
    const double cc2 = m * l * lc * w1 * w1 * s2;
    const double cq12 = sc.c12;
    const double g1 = (m * lc + m * l) * g * sc.c1 + m * lc * g * cq12;
    const double g2 = m * lc * g * cq12;
    const double u1 = -damping * w1, u2 = u[0] - damping * w2;
    const double det = d11 * d22 - d12 * d21;
    dx[0] = w1;
    dx[1] = w2;
    dx[2] = (d22 * (u1 - cc1 - g1) - d12 * (u2 - cc2 - g2)) / det;
    dx[3] = (d11 * (u2 - cc2 - g2) - d21 * (u1 - cc1 - g1)) / det;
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
      if (segment_hits_rect(j.bx, j.by, j.ex, j.ey, b) || segment_hits_rect(j.ex, j.ey, j.tx, j.ty, b))
        return true;
    return false;
  }
  static bool collides(const State& x, const World& w) {
    const double q1 = x[0] - kPi / 2, q12 = q1 + x[1];
    return collides(
        x, StepCache{std::cos(q1), std::sin(q1), std::cos(q12), std::sin(q12), 0.0, 0.0}, w);
  }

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
};

}  // namespace mpcmpnet
