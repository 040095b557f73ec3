// Dynamics invariants, bounds and wrapping, generic over every system.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "mpcmpnet/core/trig.hpp"
#include "mpcmpnet/propagate/propagate.hpp"
#include "mpcmpnet/world/generate.hpp"
#include "systems_fixture.hpp"

using namespace mpcmpnet;

template <class S>
class SystemTest : public ::testing::Test {};
TYPED_TEST_SUITE(SystemTest, AllSystems, SystemNames);

TYPED_TEST(SystemTest, RandomPropagationStaysInBoundsAndWrapped) {
  using S = TypeParam;
  const World w = empty_world<S>();
  Rng r(7);
  for (int trial = 0; trial < 200; ++trial) {
    auto x = S::sample_state(r);
    if (!is_valid<S>(x, w)) continue;
    auto u = sample_control<S>(r);
    // Out-of-range controls are clipped, never propagated as given.
    for (int i = 0; i < S::kControlDim; ++i) u[i] *= 3.0;
    const int steps = 200;
    const int done = propagate<S>(x, u, steps, w);
    EXPECT_LE(done, steps);
    EXPECT_TRUE(S::in_bounds(x)) << format_vector(x.data(), S::kStateDim);
    for (int i = 0; i < S::kStateDim; ++i) {
      EXPECT_TRUE(std::isfinite(x[i]));
      if (S::kIsAngle[i]) {
        EXPECT_GE(x[i], -kPi);
        EXPECT_LE(x[i], kPi);
      }
    }
  }
}

TYPED_TEST(SystemTest, SampledStatesAreInBounds) {
  using S = TypeParam;
  Rng r(11);
  for (int i = 0; i < 1000; ++i) EXPECT_TRUE(S::in_bounds(S::sample_state(r)));
}

TYPED_TEST(SystemTest, DistanceIsAMetricOnSamples) {
  using S = TypeParam;
  Rng r(3);
  for (int i = 0; i < 300; ++i) {
    const auto a = S::sample_state(r), b = S::sample_state(r), c = S::sample_state(r);
    EXPECT_NEAR(S::distance(a, a), 0.0, 1e-9);
    EXPECT_NEAR(S::distance(a, b), S::distance(b, a), 1e-9);
    EXPECT_GE(S::distance(a, b), 0.0);
    EXPECT_LE(S::distance(a, c), S::distance(a, b) + S::distance(b, c) + 1e-6);
  }
}

TYPED_TEST(SystemTest, NormalisationRoundTrip) {
  using S = TypeParam;
  Rng r(5);
  for (int i = 0; i < 100; ++i) {
    const auto x = S::sample_state(r);
    double n[S::kStateDim];
    normalize_state<S>(x, n);
    for (int k = 0; k < S::kStateDim; ++k) EXPECT_LE(std::fabs(n[k]), 1.0 + 1e-12);
    const auto y = denormalize_state<S>(n);
    EXPECT_LT(max_component_difference<S>(x, y), 1e-9);
  }
}

TYPED_TEST(SystemTest, PropagationIsDeterministic) {
  using S = TypeParam;
  const World w = empty_world<S>();
  Rng r1(9), r2(9);
  for (int i = 0; i < 20; ++i) {
    auto a = S::sample_state(r1), b = S::sample_state(r2);
    auto u = sample_control<S>(r1), v = sample_control<S>(r2);
    EXPECT_EQ(propagate<S>(a, u, 100, w), propagate<S>(b, v, 100, w));
    EXPECT_EQ(a, b);
  }
}

TYPED_TEST(SystemTest, ZeroStepsLeavesStateUnchanged) {
  using S = TypeParam;
  const World w = empty_world<S>();
  Rng r(1);
  auto x = S::sample_state(r);
  const auto x0 = x;
  EXPECT_EQ(propagate<S>(x, sample_control<S>(r), 0, w), 0);
  EXPECT_EQ(x, x0);
}

// propagate_until stops right after the first step whose state satisfies the predicate, at the
// state propagate() reaches in that many steps, and otherwise equals propagate().
TYPED_TEST(SystemTest, PropagateUntilStopsAtTheFirstStateThatSatisfiesThePredicate) {
  using S = TypeParam;
  const World w = generate_world(S::kName, 0);
  Rng r(12);
  int stopped_runs = 0;
  for (int i = 0; i < 40; ++i) {
    typename S::State x0;
    do x0 = S::sample_state(r);
    while (!is_valid<S>(x0, w));
    const auto u = sample_control<S>(r);
    const int stop_at = 1 + static_cast<int>(r.uniform_int(0, 60));
    int calls = 0;
    bool stopped = false;
    auto x = x0;
    const int n = propagate_until<S>(
        x, u, 50, w, [&](const typename S::State&) { return ++calls == stop_at; }, stopped);
    auto y = x0;
    const int full = propagate<S>(y, u, 50, w);
    EXPECT_EQ(stopped, stop_at <= full);
    EXPECT_EQ(n, stopped ? stop_at : full);
    EXPECT_EQ(calls, n);
    auto z = x0;
    EXPECT_EQ(propagate<S>(z, u, n, w), n);
    EXPECT_EQ(x, z);
    stopped_runs += stopped;
  }
  EXPECT_GT(stopped_runs, 5);
}

TEST(Wrap, SingleCorrectionAsSpecified) {
  EXPECT_DOUBLE_EQ(wrap_angle_once(kPi + 0.1), -kPi + 0.1);
  EXPECT_DOUBLE_EQ(wrap_angle_once(-kPi - 0.1), kPi - 0.1);
  EXPECT_DOUBLE_EQ(wrap_angle_once(1.0), 1.0);
  EXPECT_NEAR(wrap_angle(7 * kPi + 0.5), -kPi + 0.5, 1e-12);
  EXPECT_NEAR(angle_distance(kPi - 0.1, -kPi + 0.1), 0.2, 1e-12);
}

// angle_distance skips fmod for angles less than 3π apart; it must agree with the full wrap
// everywhere, within [0, π], including far outside one turn.
TEST(Wrap, AngleDistanceAgreesWithTheFullWrap) {
  Rng r(4);
  for (int i = 0; i < 20000; ++i) {
    const double span = i < 10000 ? kPi : 20 * kPi;
    const double a = r.uniform(-span, span), b = r.uniform(-span, span);
    const double d = angle_distance(a, b);
    EXPECT_GE(d, 0.0);
    EXPECT_LE(d, kPi);
    EXPECT_NEAR(d, std::fabs(wrap_angle(a - b)), 1e-12) << a << " " << b;
    EXPECT_EQ(d, angle_distance(b, a));
  }
  EXPECT_EQ(angle_distance(1.0, 1.0), 0.0);
  EXPECT_NEAR(angle_distance(0.0, 2 * kPi), 0.0, 1e-15);
  EXPECT_NEAR(angle_distance(-kPi, kPi), 0.0, 1e-15);
}

// Acrobot energy: T = ½ωᵀD(q2)ω, V = (m·lc + m·l)·g·sin q1 + m·lc·g·sin(q1+q2), q1 = θ1 − π/2.
// With zero torque only the joint damping removes energy: E(T) = E(0) − ∫ 0.1(ω1² + ω2²) dt.
// The Euler balance error must shrink with dt (first order).
double acrobot_energy(const Acrobot::State& x) {
  using A = Acrobot;
  const double q1 = x[0] - kPi / 2, q2 = x[1], w1 = x[2], w2 = x[3];
  const double d11 = A::m * A::lc * A::lc +
                     A::m * (A::l * A::l + A::lc * A::lc + 2 * A::l * A::lc * std::cos(q2)) +
                     A::I1 + A::I2;
  const double d22 = A::m * A::lc * A::lc + A::I2;
  const double d12 = A::m * (A::lc * A::lc + A::l * A::lc * std::cos(q2)) + A::I2;
  const double T = 0.5 * (d11 * w1 * w1 + 2 * d12 * w1 * w2 + d22 * w2 * w2);
  const double V =
      (A::m * A::lc + A::m * A::l) * A::g * std::sin(q1) + A::m * A::lc * A::g * std::sin(q1 + q2);
  return T + V;
}

double acrobot_balance_error(double dt) {
  const World w = empty_world<Acrobot>();
  Acrobot::State x{0.6, -0.4, 0.0, 0.0};
  const double e0 = acrobot_energy(x);
  double dissipated = 0;
  const int steps = static_cast<int>(std::lround(1.0 / dt));
  for (int k = 0; k < steps; ++k) {
    const auto before = x;
    euler_step<Acrobot>(x, {0.0}, dt);
    const double w1 = 0.5 * (before[2] + x[2]), w2 = 0.5 * (before[3] + x[3]);
    dissipated += Acrobot::damping * (w1 * w1 + w2 * w2) * dt;
    EXPECT_LT(std::fabs(x[2]), 6.0);  // never clipped in this test
    EXPECT_LT(std::fabs(x[3]), 6.0);
  }
  return std::fabs(acrobot_energy(x) - e0 + dissipated);
}

TEST(Acrobot, EnergyBalanceConvergesAsDtShrinks) {
  const double e1 = acrobot_balance_error(1e-3), e2 = acrobot_balance_error(1e-4);
  EXPECT_LT(e2, 0.2 * e1);
  EXPECT_LT(e2, 1e-2);
}

TEST(Acrobot, HangingAtRestStaysAtRest) {
  const World w = empty_world<Acrobot>();
  Acrobot::State x{0, 0, 0, 0};
  EXPECT_EQ(propagate<Acrobot>(x, {0.0}, 500, w), 500);
  EXPECT_LT(max_component_difference<Acrobot>(x, {0, 0, 0, 0}), 1e-9);
}

// Cart-pole: E = ½(M+m)v² + m·L·v·ω·cosθ + ½(I + m·L²)ω² − m·g·L·cosθ, conserved when a = 0.
double cartpole_energy(const CartPole::State& x) {
  using C = CartPole;
  return 0.5 * (C::M + C::m) * x[1] * x[1] + C::m * C::L * x[1] * x[3] * std::cos(x[2]) +
         0.5 * (C::I + C::m * C::L * C::L) * x[3] * x[3] - C::m * C::g * C::L * std::cos(x[2]);
}

double cartpole_drift(double dt) {
  const World w = empty_world<CartPole>();
  CartPole::State x{0.0, 0.5, 1.0, 0.0};
  const double e0 = cartpole_energy(x);
  const int steps = static_cast<int>(std::lround(2.0 / dt));
  for (int k = 0; k < steps; ++k) euler_step<CartPole>(x, {0.0}, dt);
  EXPECT_LT(std::fabs(x[3]), 2.0);  // not clipped
  return std::fabs(cartpole_energy(x) - e0);
}

TEST(CartPole, EnergyConservedAsDtShrinks) {
  const double e1 = cartpole_drift(1e-3), e2 = cartpole_drift(1e-4);
  EXPECT_LT(e2, 0.2 * e1);
  EXPECT_LT(e2, 0.05);
}

TEST(CartPole, LeavingTheTrackIsInvalid) {
  const World w = empty_world<CartPole>();
  CartPole::State x{29.9, 40.0, 0.0, 0.0};
  const int done = propagate<CartPole>(x, {300.0}, 1000, w);
  EXPECT_LT(done, 1000);
  EXPECT_LE(x[0], 30.0);
}

TEST(Car, DrivesAlongClockwiseHeading) {
  const World w = empty_world<Car>();
  Car::State x{0, 0, kPi / 2};  // heading (cos θ, −sin θ) = (0, −1)
  EXPECT_EQ(propagate<Car>(x, {1.0, 0.0}, 500, w), 500);
  EXPECT_NEAR(x[0], 0.0, 1e-9);
  EXPECT_NEAR(x[1], -1.0, 1e-9);
}

TEST(Quadrotor, QuaternionStaysUnit) {
  const World w = empty_world<Quadrotor>();
  Rng r(2);
  for (int t = 0; t < 50; ++t) {
    auto x = Quadrotor::sample_state(r);
    for (int i = 0; i < 3; ++i) x[i] = 0;
    const auto u = sample_control<Quadrotor>(r);
    for (int k = 0; k < 200; ++k) {
      euler_step<Quadrotor>(x, u, Quadrotor::kDt);
      const double n = std::sqrt(x[3] * x[3] + x[4] * x[4] + x[5] * x[5] + x[6] * x[6]);
      ASSERT_NEAR(n, 1.0, 1e-12);
    }
  }
}

TEST(Quadrotor, HoverThrustBalancesGravity) {
  Quadrotor::State x{};
  x[6] = 1.0;
  Quadrotor::State dx;
  Quadrotor::derivative(x, {-9.81, 0, 0, 0}, dx);
  for (int i = 0; i < 13; ++i) EXPECT_NEAR(dx[i], 0.0, 1e-12) << i;
}

TEST(Quadrotor, SampledQuaternionsAreUnit) {
  Rng r(4);
  double mean_abs_w = 0;
  for (int i = 0; i < 2000; ++i) {
    const auto x = Quadrotor::sample_state(r);
    EXPECT_NEAR(std::sqrt(x[3] * x[3] + x[4] * x[4] + x[5] * x[5] + x[6] * x[6]), 1.0, 1e-12);
    mean_abs_w += std::fabs(x[6]) / 2000;
  }
  // A uniform point on S³ has density (2/π)√(1−w²) in w, so E|w| = 4/(3π) ≈ 0.424.
  EXPECT_NEAR(mean_abs_w, 4.0 / (3.0 * kPi), 0.02);
}

TEST(Registry, UnknownSystemIsAClearError) {
  try {
    visit_system("pendulum", [](auto) { return 0; });
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown system 'pendulum'"), std::string::npos);
  }
}

// The per-step cache (HasStepCache) must not change any result: a cached Euler step equals
// euler_step<S> + is_valid<S> bit for bit, in a cluttered world, for states near obstacles too.
TYPED_TEST(SystemTest, CachedStepEqualsUncachedStep) {
  using S = TypeParam;
  const World w = generate_world(S::kName, 0);
  Rng r(11);
  int valid = 0, invalid = 0;
  for (int trial = 0; trial < 300; ++trial) {
    auto x = S::sample_state(r);
    if (!is_valid<S>(x, w)) continue;
    const auto u = sample_control<S>(r);
    auto c = step_cache<S>(x);
    const int steps = std::max(100, static_cast<int>(2.0 / S::kDt));  // about 2 s of motion
    for (int k = 0; k < steps; ++k) {
      typename S::State expected = x, next;
      euler_step<S>(expected, u, S::kDt);
      const bool expected_valid = is_valid<S>(expected, w);
      StepCache<S> c_next{};
      const bool ok = euler_step_valid<S>(x, c, u, S::kDt, w, next, c_next);
      ASSERT_EQ(ok, expected_valid);
      for (int i = 0; i < S::kStateDim; ++i) ASSERT_EQ(next[i], expected[i]) << "component " << i;
      if (!ok) {
        ++invalid;
        break;
      }
      ++valid;
      x = next;
      c = c_next;
    }
  }
  EXPECT_GT(valid, 1000);
  EXPECT_GT(invalid, 10);  // the world is cluttered enough to end many rollouts
}

// sincos_poly (core/trig.hpp) is within 2 ulp of libm over the angles the dynamics see and
// beyond, small arguments included; its four-lane form equals the scalar form bit for bit;
// NaN and ±∞ give NaN.
TEST(Trig, PolynomialSinCosMatchesLibmAndItsLanes) {
  Rng r(5);
  int mismatches = 0;
  for (int i = 0; i < 200000; ++i) {
    const double x = i % 4 == 0 ? r.uniform(-1e-3, 1e-3) : r.uniform(-20.0, 20.0);
    const SinCos<double> p = sincos_poly(x);
    const double s = std::sin(x), c = std::cos(x);
    // 2 ulp of the result, or of 1 near a zero of sin/cos (absolute 2 · 2^-53 there).
    EXPECT_LE(std::fabs(p.sin - s), 2 * std::max(std::fabs(std::nextafter(s, 2.0) - s), 1.2e-16))
        << "x " << x;
    EXPECT_LE(std::fabs(p.cos - c), 2 * std::max(std::fabs(std::nextafter(c, 2.0) - c), 1.2e-16))
        << "x " << x;
    const simd::f64x4 v{x, -x, 0.5 * x, x + kPi};
    const SinCos<simd::f64x4> l = sincos_poly(v);
    for (int j = 0; j < 4; ++j) {
      const SinCos<double> one = sincos_poly(v[j]);
      mismatches += std::memcmp(&one.sin, &l.sin[j], sizeof(double)) != 0 ||
                    std::memcmp(&one.cos, &l.cos[j], sizeof(double)) != 0;
    }
  }
  EXPECT_EQ(mismatches, 0);
  EXPECT_EQ(sincos_poly(0.0).sin, 0.0);
  EXPECT_EQ(sincos_poly(0.0).cos, 1.0);
  for (const double bad : {std::nan(""), HUGE_VAL, -HUGE_VAL}) {
    EXPECT_TRUE(std::isnan(sincos_poly(bad).sin));
    EXPECT_TRUE(std::isnan(sincos_poly(bad).cos));
  }
}
