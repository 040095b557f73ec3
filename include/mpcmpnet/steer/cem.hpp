#pragma once
// CEM-MPC steering (docs/PLANNERS.md; Alg. 1 of the paper) and random shooting; their kernels
// are steer/kernels.hpp, what they return steer/edge.hpp, batches of them steer/batch.hpp.
//
// Rollouts: the n_sample sequences of one iteration live in structure-of-arrays buffers
// (u[(s·C + c)·n + i], steps[s·n + i], x[d·n + i]) allocated once per thread. A rollout ends
// when it hits an obstacle or the bounds (+collision_penalty), reaches the target within
// converge_r, or runs out of segments. Every step uses exactly the scalar arithmetic of
// propagate<S> (euler_step_valid<S>), so the loss CEM ranks is the loss of the edge
// it returns, and the edge replays bit for bit.
//
// Result: the prefix of the best sequence seen (cut at segment boundaries, or where its rollout
// stopped) whose end state has the lowest loss, rebuilt by replaying with propagate<S>.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "mpcmpnet/core/rng.hpp"
#include "mpcmpnet/core/thread_pool.hpp"
#include "mpcmpnet/steer/edge.hpp"
#include "mpcmpnet/steer/kernels.hpp"
#include "mpcmpnet/steer/settings.hpp"
#include "mpcmpnet/systems/system.hpp"

namespace mpcmpnet {

// ---- CEM --------------------------------------------------------------------------------------

// One steering problem. `c` must pass validate_cem_settings (cem_defaults do). Deterministic in
// (inputs, the state of rng). `e` is overwritten (its segment buffer is reused).
// With a pool, each iteration's rollouts are shared by its workers (same result); leave it out
// when many steers run in parallel instead (BatchSteer).
template <System S>
void cem_steer(const World& w, const typename S::State& start, const typename S::State& target,
               const CemSettings& c, Rng& rng, SteerScratch<S>& sc, SteerEdge<S>& e,
               ThreadPool* pool = nullptr) {
  using namespace steer_detail;
  constexpr int C = S::kControlDim;
  if (!begin_edge<S>(w, start, target, c, e)) return;
  const int n = c.n_sample, nt = c.n_t, ne = std::min(c.n_elite, c.n_sample);
  sc.prepare(n, nt);
  sc.any_valid_step = false;
  for (int s = 0; s < nt; ++s) {
    for (int q = 0; q < C; ++q) {
      sc.mu_u[static_cast<std::size_t>(s) * C + q] = c.mu_u[q];
      sc.sig_u[static_cast<std::size_t>(s) * C + q] = c.sigma_u[q];
    }
    sc.mu_t[s] = c.mu_t;
    sc.sig_t[s] = c.sigma_t;
  }
  double best_loss = std::numeric_limits<double>::infinity();
  int best_done = 0, no_improve = 0;
  const double st = c.step_size;
  while (e.iterations < c.max_total_it) {
    ++e.iterations;
    const double* z = sc.z.data();
    fill_normals(rng, sc.z.data(), static_cast<std::size_t>(n) * nt * (C + 1));
    for (int i = 0; i < n; ++i)
      for (int s = 0; s < nt; ++s) {
        for (int q = 0; q < C; ++q) {
          const std::size_t k = static_cast<std::size_t>(s) * C + q;
          sc.U(s, q, i) = clip(sc.mu_u[k] + sc.sig_u[k] * *z++, S::kControlLo[q], S::kControlHi[q]);
        }
        const double t = clip(sc.mu_t[s] + sc.sig_t[s] * *z++, 0.0, c.t_max);
        sc.T(s, i) = t;
        sc.Steps(s, i) = duration_steps(t, S::kDt);
      }
    e.steps_simulated += rollout_best<S>(w, start, target, c, sc, pool);
    e.rollouts += n;
    for (int i = 0; i < n; ++i) sc.order[i] = i;
    std::partial_sort(sc.order.begin(), sc.order.begin() + ne, sc.order.begin() + n,
                      [&](int a, int b) {
                        return sc.loss[a] < sc.loss[b] || (sc.loss[a] == sc.loss[b] && a < b);
                      });
    const int top = sc.order[0];
    if (sc.loss[top] < best_loss) {
      best_loss = sc.loss[top];
      best_done = sc.done[top];
      keep_best<S>(sc, top);
      no_improve = 0;
    } else {
      ++no_improve;
    }
    if (best_loss < c.converge_r || no_improve >= c.max_it) break;
    // Smoothed Gaussian update from the elites.
    for (int s = 0; s < nt; ++s) {
      for (int q = 0; q < C; ++q) {
        double m = 0, v = 0;
        for (int k = 0; k < ne; ++k) m += sc.U(s, q, sc.order[k]);
        m /= ne;
        for (int k = 0; k < ne; ++k) {
          const double d = sc.U(s, q, sc.order[k]) - m;
          v += d * d;
        }
        const double sd = std::sqrt(v / ne);
        const std::size_t kk = static_cast<std::size_t>(s) * C + q;
        sc.mu_u[kk] = st * m + (1 - st) * sc.mu_u[kk];
        sc.sig_u[kk] = st * sd + (1 - st) * sc.sig_u[kk];
      }
      double m = 0, v = 0;
      for (int k = 0; k < ne; ++k) m += sc.T(s, sc.order[k]);
      m /= ne;
      for (int k = 0; k < ne; ++k) {
        const double d = sc.T(s, sc.order[k]) - m;
        v += d * d;
      }
      sc.mu_t[s] = st * m + (1 - st) * sc.mu_t[s];
      sc.sig_t[s] = st * std::sqrt(v / ne) + (1 - st) * sc.sig_t[s];
    }
  }
  build_edge<S>(w, c, sc, best_done, e);
}

template <System S>
SteerEdge<S> cem_steer(const World& w, const typename S::State& start,
                       const typename S::State& target, const CemSettings& c, Rng& rng) {
  SteerScratch<S> sc;
  SteerEdge<S> e;
  cem_steer<S>(w, start, target, c, rng, sc, e);
  return e;
}

// ---- random shooting ---------------------------------------------------------------------------

// n_rollouts sequences of c.n_t segments, controls uniform in the bounds and durations uniform
// in [0, c.t_max]; the lowest-loss one (collision penalty included) gives the edge, built as for
// CEM. Rollouts are done in chunks of c.n_sample (shared by the pool's workers, if given).
template <System S>
void random_shooting(const World& w, const typename S::State& start,
                     const typename S::State& target, const CemSettings& c, int n_rollouts,
                     Rng& rng, SteerScratch<S>& sc, SteerEdge<S>& e, ThreadPool* pool = nullptr) {
  using namespace steer_detail;
  constexpr int C = S::kControlDim;
  if (!begin_edge<S>(w, start, target, c, e)) return;
  const int chunk = std::max(1, c.n_sample), nt = c.n_t;
  sc.any_valid_step = false;
  double best_loss = std::numeric_limits<double>::infinity();
  int best_done = 0;
  for (int left = std::max(1, n_rollouts); left > 0; left -= chunk) {
    const int n = std::min(chunk, left);
    sc.prepare(n, nt);
    ++e.iterations;
    for (int i = 0; i < n; ++i)
      for (int s = 0; s < nt; ++s) {
        for (int q = 0; q < C; ++q) sc.U(s, q, i) = rng.uniform(S::kControlLo[q], S::kControlHi[q]);
        const double t = rng.uniform(0.0, c.t_max);
        sc.T(s, i) = t;
        sc.Steps(s, i) = duration_steps(t, S::kDt);
      }
    e.steps_simulated += rollout_best<S>(w, start, target, c, sc, pool);
    e.rollouts += n;
    int top = 0;
    for (int i = 1; i < n; ++i)
      if (sc.loss[i] < sc.loss[top]) top = i;
    if (sc.loss[top] < best_loss) {
      best_loss = sc.loss[top];
      best_done = sc.done[top];
      keep_best<S>(sc, top);
    }
    if (best_loss < c.converge_r) break;
  }
  build_edge<S>(w, c, sc, best_done, e);
}

}  // namespace mpcmpnet
