// Hand-checked collision cases for every system (touching counts as collision).
#include <gtest/gtest.h>

#include <cmath>

#include "mpcmpnet/core/rng.hpp"
#include "mpcmpnet/systems/registry.hpp"
#include "mpcmpnet/world/collision.hpp"

using namespace mpcmpnet;

namespace {
World world_with(const char* system, double width, std::vector<std::array<double, 3>> centers) {
  return make_world(system, width, centers);
}
}  // namespace

TEST(Collision, SegmentRect) {
  Box b{{0, 0, 0}, {1, 1, 0}};
  EXPECT_TRUE(segment_hits_rect(-1, 0.5, 2, 0.5, b));       // crosses
  EXPECT_TRUE(segment_hits_rect(0.2, 0.2, 0.8, 0.8, b));    // inside
  EXPECT_TRUE(segment_hits_rect(1, -1, 1, 2, b));           // along an edge
  EXPECT_FALSE(segment_hits_rect(-1, 1.5, 2, 1.5, b));      // above
  EXPECT_FALSE(segment_hits_rect(1.5, -0.1, 3, 0.9, b));    // right, diagonal
  EXPECT_FALSE(segment_hits_rect(-0.6, 0.5, 0.5, 1.6, b));  // passes the corner outside
  EXPECT_TRUE(segment_hits_rect(-0.4, 0.5, 0.5, 1.4, b));   // clips the corner
}

// The four-lane segment test is the scalar one on every lane: random segments, segments that
// end on or a rounding error away from an edge, and segments far from the box (the lanes' early
// exit).
TEST(Collision, SegmentRectLanesEqualScalar) {
  Rng r(41);
  const Box b{{-2, 1.75, 0}, {2, 5.75, 0}};
  int hits = 0, misses = 0;
  for (int rep = 0; rep < 20000; ++rep) {
    double x0[4], y0[4], x1[4], y1[4];
    for (int j = 0; j < 4; ++j) {
      const double spread = rep % 3 == 0 ? 40.0 : 6.0;
      x0[j] = r.uniform(-spread, spread);
      y0[j] = r.uniform(-spread, spread);
      x1[j] = x0[j] + r.uniform(-5, 5);
      y1[j] = y0[j] + r.uniform(-5, 5);
      if (rep % 5 == 1) {  // an end on an edge, or next to it
        const double edge = (j % 2 ? b.hi[0] : b.lo[0]);
        x1[j] = std::nextafter(edge, j < 2 ? -1e9 : 1e9) + (rep % 10 == 1 ? 0.0 : 1e-12);
      }
      if (rep % 7 == 2) y0[j] = y1[j] = b.lo[1];  // along the bottom edge's line
    }
    using V = simd::f64x4;
    const simd::mask4 m =
        segment_hits_rect_lanes(V{x0[0], x0[1], x0[2], x0[3]}, V{y0[0], y0[1], y0[2], y0[3]},
                                V{x1[0], x1[1], x1[2], x1[3]}, V{y1[0], y1[1], y1[2], y1[3]}, b);
    for (int j = 0; j < 4; ++j) {
      const bool scalar = segment_hits_rect(x0[j], y0[j], x1[j], y1[j], b);
      ASSERT_EQ(m[j] != 0, scalar) << "rep " << rep << " lane " << j;
      (scalar ? hits : misses)++;
    }
  }
  EXPECT_GT(hits, 5000);
  EXPECT_GT(misses, 5000);
}

TEST(Collision, Acrobot) {
  // Hanging: links along x = 0 from (0,0) to (0,−40).
  EXPECT_TRUE(Acrobot::collides({0, 0, 0, 0}, world_with("acrobot", 6, {{0, -30, 0}})));
  EXPECT_TRUE(Acrobot::collides({0, 0, 0, 0}, world_with("acrobot", 6, {{2.9, -30, 0}})));
  EXPECT_FALSE(Acrobot::collides({0, 0, 0, 0}, world_with("acrobot", 6, {{3.1, -30, 0}})));
  EXPECT_FALSE(Acrobot::collides({0, 0, 0, 0}, world_with("acrobot", 6, {{0, -43.1, 0}})));
  // Horizontal: elbow (20, 0), tip (40, 0).
  const Acrobot::State h{kPi / 2, 0, 0, 0};
  EXPECT_TRUE(Acrobot::collides(h, world_with("acrobot", 6, {{30, 2.9, 0}})));
  EXPECT_FALSE(Acrobot::collides(h, world_with("acrobot", 6, {{30, 3.1, 0}})));
  // Bent elbow: θ2 = π/2 puts the second link pointing up from (20, 0) to (20, 20).
  const Acrobot::State bent{kPi / 2, kPi / 2, 0, 0};
  const auto j = Acrobot::joints(bent);
  EXPECT_NEAR(j.tx, 20.0, 1e-9);
  EXPECT_NEAR(j.ty, 20.0, 1e-9);
  EXPECT_TRUE(Acrobot::collides(bent, world_with("acrobot", 6, {{22, 10, 0}})));
  EXPECT_FALSE(Acrobot::collides(bent, world_with("acrobot", 6, {{30, 10, 0}})));
}

TEST(Collision, CartPole) {
  // Hanging pole: (x, 0.5) to (x, −2).
  EXPECT_TRUE(CartPole::collides({0, 0, 0, 0}, world_with("cartpole", 4, {{0, -2.75, 0}})));
  EXPECT_FALSE(CartPole::collides({0, 0, 0, 0}, world_with("cartpole", 4, {{3, -2.75, 0}})));
  EXPECT_FALSE(CartPole::collides({0, 0, 0, 0}, world_with("cartpole", 4, {{0, 3.75, 0}})));
  // Upright pole reaches y = 3.0; an obstacle at 3.75 spans y ≥ 1.75.
  EXPECT_TRUE(CartPole::collides({0, 0, kPi, 0}, world_with("cartpole", 4, {{0, 3.75, 0}})));
  // Horizontal pole (θ = π/2): (0, 0.5) to (2.5, 0.5); touching at the corner counts.
  EXPECT_TRUE(CartPole::collides({0, 0, kPi / 2, 0}, world_with("cartpole", 4, {{4.4, 2.4, 0}})));
  EXPECT_FALSE(CartPole::collides({0, 0, kPi / 2, 0}, world_with("cartpole", 4, {{4.6, 2.4, 0}})));
  // The cart itself never collides (only the pole does).
  EXPECT_FALSE(CartPole::collides({0, 0, kPi, 0}, world_with("cartpole", 4, {{0, -2.75, 0}})));
}

TEST(Collision, Car) {
  // Axis-aligned car: x ∈ [−1, 1], y ∈ [−0.5, 0.5].
  EXPECT_TRUE(Car::collides({0, 0, 0}, world_with("car", 8, {{5, 0, 0}})));
  EXPECT_FALSE(Car::collides({0, 0, 0}, world_with("car", 8, {{5.1, 0, 0}})));
  EXPECT_TRUE(Car::collides({0, 0, 0}, world_with("car", 8, {{0, 4.5, 0}})));
  EXPECT_FALSE(Car::collides({0, 0, 0}, world_with("car", 8, {{0, 4.6, 0}})));
  // Rotated 45°: the edge between two corners lies on x + y = 0.707 (first quadrant). A box whose
  // lower-left corner is at (0.5, 0.5) misses the car although it overlaps the car's bounding box.
  EXPECT_FALSE(Car::collides({0, 0, kPi / 4}, world_with("car", 8, {{4.5, 4.5, 0}})));
  EXPECT_TRUE(Car::collides({0, 0, kPi / 4}, world_with("car", 8, {{4.3, 4.3, 0}})));
  // The far corner along x reaches 1.0607.
  EXPECT_TRUE(Car::collides({0, 0, kPi / 4}, world_with("car", 8, {{5.05, 0, 0}})));
  EXPECT_FALSE(Car::collides({0, 0, kPi / 4}, world_with("car", 8, {{5.07, 0, 0}})));
}

TEST(Collision, Quadrotor) {
  Quadrotor::State x{};
  x[6] = 1;  // identity: tips at (±0.25, 0, 0), (0, ±0.25, 0)
  EXPECT_TRUE(Quadrotor::collides(x, world_with("quadrotor", 1, {{0.75, 0, 0}})));
  EXPECT_FALSE(Quadrotor::collides(x, world_with("quadrotor", 1, {{0.76, 0, 0}})));
  EXPECT_TRUE(Quadrotor::collides(x, world_with("quadrotor", 1, {{0, 0, 0.5}})));
  EXPECT_FALSE(Quadrotor::collides(x, world_with("quadrotor", 1, {{0, 0, 0.51}})));
  // 45° about z: tips at (±0.177, ±0.177, 0); the x extent shrinks to 0.177.
  Quadrotor::State z45{};
  z45[5] = std::sin(kPi / 8);
  z45[6] = std::cos(kPi / 8);
  EXPECT_FALSE(Quadrotor::collides(z45, world_with("quadrotor", 1, {{0.7, 0, 0}})));
  EXPECT_TRUE(Quadrotor::collides(z45, world_with("quadrotor", 1, {{0.67, 0, 0}})));
  // 90° about x: body y axis → world z; tips reach z = ±0.25.
  Quadrotor::State x90{};
  x90[3] = std::sin(kPi / 4);
  x90[6] = std::cos(kPi / 4);
  const auto tips = Quadrotor::arm_tips(x90);
  EXPECT_NEAR(tips[2][2], 0.25, 1e-12);
  EXPECT_TRUE(Quadrotor::collides(x90, world_with("quadrotor", 1, {{0, 0, 0.74}})));
  EXPECT_FALSE(Quadrotor::collides(x90, world_with("quadrotor", 1, {{0, 0, 0.76}})));
  // 90° about x maps the thrust axis to world −y: v̇y = −u0·(−1)·… = −10 for u0 = −10.
  Quadrotor::State dx;
  Quadrotor::derivative(x90, {-10, 0, 0, 0}, dx);
  EXPECT_NEAR(dx[7], 0.0, 1e-12);
  EXPECT_NEAR(dx[8], -10.0, 1e-9);
  EXPECT_NEAR(dx[9], -9.81, 1e-9);
}

TEST(Collision, QuadrotorBodyFrameMatchesThrustDirection) {
  // The collision rotation's third column (c0 × c1) is the dynamics' thrust direction
  // (docs/SYSTEMS.md, Quadrotor).
  Rng r(8);
  for (int i = 0; i < 200; ++i) {
    const auto x = Quadrotor::sample_state(r);
    double c0[3], c1[3];
    Quadrotor::body_axes(x, c0, c1);
    const double c2[3] = {c0[1] * c1[2] - c0[2] * c1[1], c0[2] * c1[0] - c0[0] * c1[2],
                          c0[0] * c1[1] - c0[1] * c1[0]};
    const double qx = x[3], qy = x[4], qz = x[5], qw = x[6];
    EXPECT_NEAR(c2[0], 2 * (qw * qy + qx * qz), 1e-12);
    EXPECT_NEAR(c2[1], 2 * (qy * qz - qw * qx), 1e-12);
    EXPECT_NEAR(c2[2], qw * qw - qx * qx - qy * qy + qz * qz, 1e-12);
  }
}

TEST(Validity, OutOfBoundsStartsAreInvalid) {
  const World w = make_world("car", 8, {});
  EXPECT_FALSE(is_valid<Car>({25.1, 0, 0}, w));
  EXPECT_FALSE(is_valid<Car>({0, 0, 3.5}, w));
  EXPECT_TRUE(is_valid<Car>({0, 0, 3.1}, w));
  const World cw = make_world("cartpole", 4, {});
  EXPECT_FALSE(is_valid<CartPole>({0, 41, 0, 0}, cw));
  Quadrotor::State q{};
  q[6] = 0.9;  // not unit
  EXPECT_FALSE(is_valid<Quadrotor>(q, make_world("quadrotor", 1, {})));
}
