#pragma once
// The post-steps of both MPC-MPNet planners, which steer tree nodes at the goal region
// (GoalSteerSettings): goal connection of the nodes added near the goal (GoalConnectSettings),
// and, in first-solution mode, polishing the first solution (PolishSettings).
#include <algorithm>
#include <span>
#include <utility>
#include <vector>

#include "mpcmpnet/planners/mpnet/search.hpp"
#include "mpcmpnet/steer/batch.hpp"

namespace mpcmpnet::mpnet_detail {

// CEM at the goal region (GoalSteerSettings): S's metric as the loss, rollouts that end on
// entering the region.
template <System S>
CemSettings goal_steer_settings(const MpnetSettings& s) {
  CemSettings c = s.cem;
  c.n_sample = s.goal_steer.samples;
  c.n_elite = std::min(c.n_elite, c.n_sample);
  c.n_t = s.goal_steer.segments;
  c.t_max = s.goal_steer.t_max;
  c.mu_t = std::min(c.mu_t, c.t_max);
  c.loss = LossKind::Metric;
  c.weights.clear();
  c.converge_r = S::kGoalRadius;
  return c;
}

template <System S>
class GoalSteps {
 public:
  using State = typename S::State;

  explicit GoalSteps(const MpnetSettings& s) : settings_(s), cem_(goal_steer_settings<S>(s)) {}

  // Goal connection: the newest queued nodes that are still alive and cheaper than the best
  // solution, up to GoalConnectSettings::batch.
  void connect(Search<S>& search, BatchSteer<S>& steer, std::int64_t it, bool& stop) {
    ids_.clear();
    std::vector<int>& queue = search.connect_queue;
    while (!queue.empty() && static_cast<int>(ids_.size()) < settings_.goal_connect.batch) {
      const int id = queue.back();
      queue.pop_back();
      const auto& n = search.tree.node(id);
      if (n.alive && n.cost < search.best_cost) ids_.push_back(id);
    }
    if (!ids_.empty()) steer_at_goal(search, ids_, steer, it, stop);
  }

  // After the search loop: polishing in first-solution mode, not past the time limit (it may
  // overrun it by one batched steer). The plan returned is the polished or improved one, so its
  // time is the first solution's.
  void finish_first_solution(Search<S>& search, LearnedSampler<S>& sampler, BatchSteer<S>& steer,
                             std::int64_t it) {
    const bool polishing = search.result.solved && settings_.polish.nodes > 0 &&
                           search.term.stop_at_first_solution &&
                           search.clock.seconds() < search.term.time_limit_s;
    if (polishing) polish(search, sampler, steer, it);
    if (polishing || (search.result.solved && search.improve.started()))
      search.report_as_first_solution();
  }

 private:
  // Steers from the nodes `from_ids` at the goal region and offers every edge that gets there
  // at a lower cost than the best. A cheaper solution whose end state SST's witness rule
  // rejects (a cheaper node nearby holds its cell) is still recorded, with no tree node. The
  // nodes are pinned meanwhile.
  void steer_at_goal(Search<S>& search, std::span<const int> from_ids, BatchSteer<S>& steer,
                     std::int64_t it, bool& stop) {
    SstTree<S>& tree = search.tree;
    from_.clear();
    for (int id : from_ids) from_.push_back(tree.node(id).x);
    to_.assign(from_.size(), search.goal);
    steer.cem(search.world, from_, to_, cem_, search.rng.next(), edges_);
    for (int p : from_ids) tree.pin(p);
    for (std::size_t i = 0; i < from_ids.size() && !stop; ++i) {
      if (!end_edge_at_goal<S>(edges_[i], search.goal, search.world, cut_)) continue;
      const int parent = from_ids[i];
      const double cost = tree.node(parent).cost + cut_.duration();
      if (!(cost < search.best_cost)) continue;
      if (search.offer(parent, cut_, it, stop) >= 0) continue;
      std::vector<EdgeSegment<S>> path = tree.path_to(parent);
      search.append_segments(cut_, it, path);
      search.record(path, cost, it, stop);
    }
    for (int p : from_ids) tree.unpin(p);
  }

  // Steers the PolishSettings::nodes best candidates at the goal region.
  void polish(Search<S>& search, LearnedSampler<S>& sampler, BatchSteer<S>& steer,
              std::int64_t it) {
    const SstTree<S>& tree = search.tree;
    const PolishSettings& s = settings_.polish;
    // (distance to the goal, id) of every candidate; ties go to the lower id.
    std::vector<std::pair<double, int>> ranked;
    for (int id = 0; id < static_cast<int>(tree.created_count()); ++id) {
      const auto& n = tree.node(id);
      if (n.alive && n.cost < search.best_cost && !in_goal_region<S>(n.x, search.goal))
        ranked.emplace_back(S::distance(n.x, search.goal), id);
    }
    const auto keep_least = [&](int n) {
      if (static_cast<int>(ranked.size()) <= n) return;
      std::nth_element(ranked.begin(), ranked.begin() + n, ranked.end());
      ranked.resize(static_cast<std::size_t>(n));
    };
    // The candidates nearest the goal, then the `nodes` of least cost + D's time-to-go.
    keep_least(std::max(s.candidates, s.nodes));
    if (search.scores_with_d(sampler) && !ranked.empty()) {
      from_.clear();
      for (const auto& r : ranked) from_.push_back(tree.node(r.second).x);
      std::vector<double> h(ranked.size());
      sampler.score(from_, search.goal, h);
      for (std::size_t i = 0; i < ranked.size(); ++i)
        ranked[i].first = tree.node(ranked[i].second).cost + h[i];
      std::sort(ranked.begin(), ranked.end());
      ranked.resize(std::min(ranked.size(), static_cast<std::size_t>(s.nodes)));
    } else {
      keep_least(s.nodes);
    }
    ids_.clear();
    for (const auto& r : ranked) ids_.push_back(r.second);
    bool stop = false;
    if (!ids_.empty()) steer_at_goal(search, ids_, steer, it, stop);
  }

  const MpnetSettings& settings_;
  CemSettings cem_;  // goal_steer_settings
  std::vector<int> ids_;
  std::vector<State> from_, to_;
  std::vector<SteerEdge<S>> edges_;
  SteerEdge<S> cut_;
};

}  // namespace mpcmpnet::mpnet_detail
