#pragma once
// Explicit Euler propagation with per-step validity (docs/SYSTEMS.md, Conventions): after each
// step enforce bounds, then check validity; stop at the first invalid state. Inline and
// allocation-free.
#include "mpcmpnet/systems/system.hpp"

namespace mpcmpnet {

template <System S>
inline void euler_step(typename S::State& x, const typename S::Control& u, double dt) {
  typename S::State dx;
  S::derivative(x, u, dx);
  for (int i = 0; i < S::kStateDim; ++i) x[i] += dt * dx[i];
  S::enforce_bounds(x);
}

// One Euler step from x, whose step cache is c: next = x + dt·f(x, u), bounds enforced. Returns
// is_valid<S>(next) and, when next is in bounds, its step cache in c_next. Bit-identical to
// euler_step<S> followed by is_valid<S>, with the shared trigonometry evaluated once per state.
template <System S>
inline bool euler_step_valid(const typename S::State& x, const StepCache<S>& c,
                             const typename S::Control& u, double dt, const World& w,
                             typename S::State& next, StepCache<S>& c_next) {
  typename S::State dx;
  if constexpr (HasStepCache<S>)
    S::derivative(x, c, u, dx);
  else
    S::derivative(x, u, dx);
  next = x;
  for (int i = 0; i < S::kStateDim; ++i) next[i] += dt * dx[i];
  S::enforce_bounds(next);
  if (!S::in_bounds(next)) return false;
  c_next = step_cache<S>(next);
  if constexpr (HasStepCache<S>)
    return !S::collides(next, c_next, w);
  else
    return !S::collides(next, w);
}

// Euler propagation that also stops, after a valid step, at the first state for which
// stop(state) holds. Returns the number of valid steps; `stopped` says whether stop() ended it.
// The one propagation loop: the functions below are this with a stop() that never holds.
template <System S, class Stop>
inline int propagate_until(typename S::State& x, typename S::Control u, int steps, const World& w,
                           Stop&& stop, bool& stopped, double dt = S::kDt) {
  clip_control<S>(u);
  stopped = false;
  StepCache<S> c = step_cache<S>(x), c_next{};
  for (int k = 0; k < steps; ++k) {
    typename S::State next;
    if (!euler_step_valid<S>(x, c, u, dt, w, next, c_next)) return k;
    x = next;
    c = c_next;
    if (stop(x)) {
      stopped = true;
      return k + 1;
    }
  }
  return steps;
}

// Euler propagation calling visit(state) after every valid step (drawing, dense replay).
template <System S, class Visit>
inline int propagate_visit(typename S::State& x, typename S::Control u, int steps, const World& w,
                           Visit&& visit, double dt = S::kDt) {
  bool stopped = false;
  return propagate_until<S>(
      x, u, steps, w,
      [&](const typename S::State& s) {
        visit(s);
        return false;
      },
      stopped, dt);
}

// Applies the (clipped) constant control u for up to `steps` steps from x, which the caller has
// checked is valid. On return x is the last valid state; the result is the number of valid
// steps completed (== steps when the whole propagation is valid).
template <System S>
inline int propagate(typename S::State& x, typename S::Control u, int steps, const World& w,
                     double dt = S::kDt) {
  return propagate_visit<S>(
      x, u, steps, w, [](const typename S::State&) {}, dt);
}

}  // namespace mpcmpnet
