#pragma once
// The learned stage with a controller (LearnedSampler::has_controller): instead of steering CEM
// at G's target, an edge is one rollout of the control C draws for its start state, held for
// the steps C gives. A rollout costs one propagation where a CEM steer costs n_sample × max_it
// of them, and it is feasible by construction: C's targets are never off what the dynamics
// reach (docs/PLANNERS.md, "Controller rollouts").
#include <span>
#include <vector>

#include "mpcmpnet/core/thread_pool.hpp"
#include "mpcmpnet/planners/mpnet/search.hpp"

namespace mpcmpnet::mpnet_detail {

// The edge from `from` holding u for `steps` steps: its valid prefix (at least one step), ended
// at its first state in the goal region. Invalid (valid = false) when the first step is.
template <System S>
void controller_edge(const World& world, const typename S::State& from,
                     const typename S::Control& u, int steps, const typename S::State& goal,
                     SteerEdge<S>& e) {
  e.start = from;
  e.target = from;
  e.segments.clear();
  typename S::State x = from;
  bool reached = false;
  const int n = propagate_until<S>(
      x, u, steps, world, [&](const typename S::State& s) { return in_goal_region<S>(s, goal); },
      reached);
  e.rollouts = 1;
  e.steps_simulated = n;
  e.iterations = 0;
  e.valid = n > 0;
  e.status = e.valid ? SteerStatus::Ok : SteerStatus::NoValidMotion;
  e.end_state = x;
  if (!e.valid) return;
  SteerSegment<S> seg;
  seg.control = u;
  clip_control<S>(seg.control);
  seg.steps = n;
  seg.duration = n * S::kDt;
  seg.state = x;
  e.segments.push_back(seg);
}

// Controller rollouts for a batch of start states: one sampler call, the propagations on the
// pool. Results do not depend on the number of threads.
template <System S>
class ControllerRollouts {
 public:
  using State = typename S::State;
  using Control = typename S::Control;

  // `towards`: C's goal for each start (empty: the query's goal for all).
  void run(LearnedSampler<S>& sampler, const World& world, std::span<const State> from,
           const State& goal, std::span<const State> towards, std::uint64_t seed, ThreadPool& pool,
           std::vector<SteerEdge<S>>& edges) {
    const std::size_t n = from.size();
    u_.resize(n);
    steps_.resize(n);
    edges.resize(n);
    if (towards.empty())
      sampler.sample_controls(from, goal, u_, steps_, seed);
    else
      sampler.sample_controls_towards(from, towards, u_, steps_, seed);
    pool.parallel_for(n, [&](std::size_t i, int) {
      controller_edge<S>(world, from[i], u_[i], std::max(1, steps_[i]), goal, edges[i]);
    });
  }

 private:
  std::vector<Control> u_;
  std::vector<int> steps_;
};

}  // namespace mpcmpnet::mpnet_detail
