#pragma once
// Stable Sparse RRT — Li, Littlefield, Bekris, "Asymptotically optimal sampling-based
// kinodynamic planning", IJRR 35(5), 2016. Each iteration: uniform random state → BestNear
// (δ_near) → uniform random control for a uniform random number of steps → if every step is
// valid, the new state competes with its witness's representative (δ_drain); losers become
// inactive and inactive leaves are pruned; branch-and-bound against the best solution.
// Generic over the system; per-iteration work is allocation-free apart from tree growth.
#include <cstdint>

#include "mpcmpnet/core/timer.hpp"
#include "mpcmpnet/planners/planner.hpp"
#include "mpcmpnet/planners/tree.hpp"
#include "mpcmpnet/propagate/propagate.hpp"

namespace mpcmpnet {

struct SstSettings {
  int min_steps = -1;  // −1 = the system's default (docs/SYSTEMS.md)
  int max_steps = -1;
  double delta_near = -1;
  double delta_drain = -1;
  double goal_bias = 0.0;  // probability of sampling the goal instead of a random state
  // true (the paper): a representative displaced from its witness becomes inactive and
  // is pruned once it is a leaf. false: it stays selectable and in the tree, which is what OMPL
  // 1.5's control::SST does (its pruning loop tests `inactive_` before anything sets it; see
  // docs/BENCHMARKS.md, "Our SST against OMPL's SST"). The witness competition is the same.
  bool prune_displaced = true;
  // true: test the goal after every integration step, and end an edge at the first state in
  // the goal region. false (the paper; OMPL): only the end state of each edge.
  bool goal_check_steps = false;
};

// −1 (unset) fields become the system's values (S::kSst*; docs/SYSTEMS.md); nothing is checked.
template <System S>
SstSettings fill_sst_defaults(SstSettings s) {
  if (s.min_steps < 0) s.min_steps = S::kSstMinSteps;
  if (s.max_steps < 0) s.max_steps = S::kSstMaxSteps;
  if (s.delta_near < 0) s.delta_near = S::kSstDeltaNear;
  if (s.delta_drain < 0) s.delta_drain = S::kSstDeltaDrain;
  return s;
}

template <System S>
SstSettings resolve_sst_settings(SstSettings s) {
  s = fill_sst_defaults<S>(s);
  if (s.min_steps < 1 || s.max_steps < s.min_steps) fail("sst", "need 1 <= min_steps <= max_steps");
  if (!(s.goal_bias >= 0 && s.goal_bias <= 1)) fail("sst", "goal_bias must be in [0, 1]");
  return s;
}

// SST's sample: the goal with probability goal_bias, else a uniform state. Without goal bias
// no extra number is drawn, so a run's random sequence does not depend on the bias being there.
template <System S>
inline typename S::State sample_sst_target(Rng& rng, const typename S::State& goal,
                                           double goal_bias) {
  return goal_bias > 0 && rng.uniform01() < goal_bias ? goal : S::sample_state(rng);
}

// One SST edge from x: `steps` steps of control u. Returns whether it is valid: every step, or,
// with goal_check_steps, every step up to the first state in the goal region, where the edge
// then ends (`steps` shortened). x is the edge's end state.
template <System S>
inline bool propagate_sst_edge(typename S::State& x, const typename S::Control& u, int& steps,
                               const World& world, const typename S::State& goal,
                               bool goal_check_steps) {
  if (!goal_check_steps) return propagate<S>(x, u, steps, world) == steps;
  bool reached = false;
  const int n = propagate_until<S>(
      x, u, steps, world, [&](const typename S::State& s) { return in_goal_region<S>(s, goal); },
      reached);
  const bool valid = n == steps || reached;
  steps = n;
  return valid;
}

// Records a new best solution and decides whether the termination asks to stop now.
inline bool record_solution(PlanResult& r, const Termination& term, double cost, double t,
                            std::int64_t iteration) {
  r.solved = true;
  r.cost = cost;
  if (r.first_solution_time_s < 0) r.first_solution_time_s = t;
  if (term.record_cost_threshold > 0 && r.threshold_time_s < 0 &&
      cost <= term.record_cost_threshold)
    r.threshold_time_s = t;
  r.cost_history.push_back({t, cost, iteration});
  if (term.stop_at_first_solution) return true;
  return term.cost_bound > 0 && cost <= term.cost_bound;
}

template <System S>
PlanResult solve_sst(const World& world, const typename S::State& start,
                     const typename S::State& goal, const Termination& term, std::uint64_t seed,
                     SstSettings settings = {}) {
  using State = typename S::State;
  const Stopwatch clock;
  settings = resolve_sst_settings<S>(settings);
  PlanResult result;
  Rng rng(seed);
  SstTree<S> tree(settings.delta_near, settings.delta_drain, S::kDt);
  tree.set_prune_displaced(settings.prune_displaced);
  tree.reset(start);
  if (in_goal_region<S>(start, goal)) {  // already there: the empty plan
    record_solution(result, term, 0.0, clock.seconds(), 0);
    result.time_s = clock.seconds();
    result.tree_size = 1;
    if (term.return_tree) result.tree = export_tree(tree);
    return result;
  }
  double best_cost = std::numeric_limits<double>::infinity();
  std::int64_t it = 0;
  EdgeSegment<S> edge;
  for (;; ++it) {
    if (term.max_iterations > 0 && it >= term.max_iterations) break;
    if ((it & 15) == 0 &&
        (clock.seconds() >= term.time_limit_s || (term.stop_requested && term.stop_requested())))
      break;
    const State target = sample_sst_target<S>(rng, goal, settings.goal_bias);
    const int parent = tree.best_near(target);
    edge.control = sample_control<S>(rng);
    edge.steps = static_cast<int>(rng.uniform_int(settings.min_steps, settings.max_steps));
    State x = tree.node(parent).x;
    if (!propagate_sst_edge<S>(x, edge.control, edge.steps, world, goal, settings.goal_check_steps))
      continue;
    const double cost = tree.node(parent).cost + edge.steps * S::kDt;
    if (!(cost < best_cost)) continue;  // branch and bound
    edge.end = x;
    const int id = tree.add_if_better(parent, x, cost, std::span<const EdgeSegment<S>>(&edge, 1));
    if (id < 0) continue;
    if (in_goal_region<S>(x, goal)) {
      best_cost = cost;
      const auto path = tree.path_to(id);
      result.segments = to_plan_segments<S>(path, S::kDt);
      if (result.cost_history.empty()) result.first_solution_stage_time = stage_time<S>(path);
      if (record_solution(result, term, cost, clock.seconds(), it)) {
        ++it;
        break;
      }
    }
  }
  result.iterations = it;
  result.tree_size = static_cast<std::int64_t>(tree.alive_count());
  result.time_s = clock.seconds();
  if (term.return_tree) result.tree = export_tree(tree);
  return result;
}

}  // namespace mpcmpnet
