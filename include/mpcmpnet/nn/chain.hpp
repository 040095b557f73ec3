#pragma once
// One greedy chain of the planners' learned link, without a tree: from x, G proposes a target
// (the goal itself with probability goal_bias), CEM steers towards it, and the chain goes on
// from where the steer ended. It ends in the goal region, at a failed steer, or after max_links
// steers. `evaluate` measures such chains; `dagger` labels the states they reach.
#include <algorithm>
#include <vector>

#include "mpcmpnet/core/rng.hpp"
#include "mpcmpnet/nn/models.hpp"
#include "mpcmpnet/planners/mpnet/controller.hpp"
#include "mpcmpnet/steer/cem.hpp"

namespace mpcmpnet {

struct ChainOutcome {
  bool reached = false;  // ended in the goal region
  bool stuck = false;    // a steer found no valid motion or no progress (`status`)
  SteerStatus status = SteerStatus::Ok;
  int links = 0;       // steers run
  double cost = 0;     // s, the steered edges' durations
  double closest = 0;  // least S::distance to the goal over the states reached (and the start)
};

// G's sample for (x, goal) (one dropout draw from rng), projected into the state bounds as the
// planners do.
template <System S>
typename S::State propose_next(NeuralModels& models, const typename S::State& x,
                               const typename S::State& goal, Rng& rng) {
  typename S::State g;
  models.sample_next(x.data(), 1, goal.data(), g.data(), rng.next());
  S::project(g);
  return g;
}

// visit(x, link) sees every state reached outside the goal region before the last link
// (link = 1, 2, …), where the chain would ask G again.
template <System S, class Visit>
ChainOutcome run_chain(const World& w, NeuralModels& models, typename S::State x,
                       const typename S::State& goal, const CemSettings& cem, double goal_bias,
                       int max_links, Rng& rng, Visit&& visit) {
  ChainOutcome out;
  out.closest = S::distance(x, goal);
  for (int link = 0; link < max_links; ++link) {
    typename S::State g = propose_next<S>(models, x, goal, rng);
    if (rng.uniform01() < goal_bias) g = goal;
    const SteerEdge<S> e = cem_steer<S>(w, x, g, cem, rng);
    ++out.links;
    if (!e.valid) {
      out.stuck = true;
      out.status = e.status;
      break;
    }
    x = e.end_state;
    out.cost += e.duration();
    out.closest = std::min(out.closest, S::distance(x, goal));
    if (in_goal_region<S>(x, goal)) {
      out.reached = true;
      break;
    }
    if (link + 1 < max_links) visit(x, link + 1);
  }
  return out;
}

// A greedy chain of the controller's rollouts: per link `samples` controls for x, each held for
// its steps from x, and (samples > 1) the valid end D scores nearest the goal in time; the
// chain goes on from there. It ends in the goal region, when no sample has a valid first step,
// or after max_links links. Rollouts end at their first state in the goal region, as the
// planners' do.
template <System S>
ChainOutcome run_controller_chain(const World& w, NeuralModels& models, typename S::State x,
                                  const typename S::State& goal, int samples, int max_links,
                                  Rng& rng) {
  using State = typename S::State;
  ChainOutcome out;
  out.closest = S::distance(x, goal);
  const auto n = static_cast<std::size_t>(std::max(1, samples));
  std::vector<State> from(n), ends;
  std::vector<typename S::Control> u(n);
  std::vector<int> steps(n);
  std::vector<double> h, cost;
  SteerEdge<S> e;
  for (int link = 0; link < max_links; ++link) {
    std::fill(from.begin(), from.end(), x);
    models.sample_controls(from.data()->data(), static_cast<int>(n), goal.data(), u.data()->data(),
                           steps.data(), rng.next());
    ends.clear();
    cost.clear();
    for (std::size_t i = 0; i < n; ++i) {
      mpnet_detail::controller_edge<S>(w, x, u[i], steps[i], goal, e);  // the planners' rollout
      if (e.valid) ends.push_back(e.end_state), cost.push_back(e.duration());
    }
    ++out.links;
    if (ends.empty()) {
      out.stuck = true;
      out.status = SteerStatus::NoValidMotion;
      break;
    }
    std::size_t pick = 0;
    if (ends.size() > 1) {
      h.resize(ends.size());
      models.score(ends.data()->data(), static_cast<int>(ends.size()), goal.data(), h.data());
      pick = static_cast<std::size_t>(std::min_element(h.begin(), h.end()) - h.begin());
    }
    x = ends[pick];
    out.cost += cost[pick];
    out.closest = std::min(out.closest, S::distance(x, goal));
    if (in_goal_region<S>(x, goal)) {
      out.reached = true;
      break;
    }
  }
  return out;
}

}  // namespace mpcmpnet
