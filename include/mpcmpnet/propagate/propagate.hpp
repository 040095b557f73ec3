#pragma once
// Explicit Euler propagation with per-step validity (SPEC preamble): after each step enforce
// bounds, then check validity; stop at the first invalid state. Inline and allocation-free.
#include "mpcmpnet/systems/system.hpp"

namespace mpcmpnet {

template <System S>
inline void euler_step(typename S::State& x, const typename S::Control& u, double dt) {
  typename S::State dx;
  S::derivative(x, u, dx);
  for (int i = 0; i < S::kStateDim; ++i) x[i] += dt * dx[i];
  S::enforce_bounds(x);
}

// Euler propagation calling visit(state) after every valid step (drawing, dense replay).
template <System S, class Visit>
inline int propagate_visit(typename S::State& x, typename S::Control u, int steps, const World& w,
                           Visit&& visit, double dt = S::kDt) {
  clip_control<S>(u);
  for (int k = 0; k < steps; ++k) {
    typename S::State next = x;
    euler_step<S>(next, u, dt);
    if (!is_valid<S>(next, w)) return k;
    x = next;
    visit(x);
  }
  return steps;
}

// Applies the (clipped) constant control u for up to `steps` steps from x, which the caller has
// checked is valid. On return x is the last valid state; the result is the number of valid
// steps completed (== steps when the whole propagation is valid).
template <System S>
inline int propagate(typename S::State& x, typename S::Control u, int steps, const World& w,
                     double dt = S::kDt) {
  return propagate_visit<S>(x, u, steps, w, [](const typename S::State&) {}, dt);
}

}  // namespace mpcmpnet
