#pragma once
// Stage 3 of both MPC-MPNet planners (ExploreSettings): SST-like exploration with random
// controls, in batches on the pool, with the radius schedules that keep a stalled tree growing.
#include <algorithm>
#include <span>
#include <vector>

#include "mpcmpnet/core/thread_pool.hpp"
#include "mpcmpnet/planners/mpnet/search.hpp"
#include "mpcmpnet/propagate/propagate_lanes.hpp"

namespace mpcmpnet::mpnet_detail {

template <System S>
class Exploration {
 public:
  using State = typename S::State;

  explicit Exploration(const MpnetSettings& s)
      : settings_(s), sst_(resolve_sst_settings<S>(s.explore.sst)) {}

  // Called once per stage-3 iteration: the SST*-style radius schedule (shrink_every), and the
  // shrink of a stalled tree (no node added in shrink_stalled iterations).
  void schedule(Search<S>& search, std::int64_t it) {
    const ExploreSettings& e = settings_.explore;
    // At stage-3 start + every, + 2 every, …; `>=` since learned_every's iterations do not call
    // this.
    bool shrink = false;
    if (e.shrink_every > 0) {
      if (next_shrink_ < 0) next_shrink_ = explore_start(settings_) + e.shrink_every;
      if (it >= next_shrink_) {
        shrink = true;
        next_shrink_ += e.shrink_every;
      }
    }
    if (grew_at_ < 0) grew_at_ = it;
    if (e.shrink_stalled > 0 && it - grew_at_ >= e.shrink_stalled) {
      shrink = true;
      grew_at_ = it;  // the next shrink after another stalled stretch
    }
    if (shrink)
      search.tree.set_radii(search.tree.delta_near() * e.shrink,
                            search.tree.delta_drain() * e.shrink);
  }

  // `n` SST iterations (MP-Path: ExploreSettings::batch; the Tree: NP): states, controls and
  // durations drawn in order, then the BestNear queries and propagations on the pool's threads
  // (the tree is only read meanwhile), then the edges offered in order with their parents
  // pinned. Each query sees the tree as it was before the batch, as the learned stages' pairs
  // do. Results do not depend on the number of threads.
  void batch(Search<S>& search, int n, std::int64_t it, bool& stop, ThreadPool& pool) {
    SstTree<S>& tree = search.tree;
    const World& world = search.world;
    const State& goal = search.goal;
    batch_.resize(static_cast<std::size_t>(n));
    for (auto& b : batch_) {
      b.sample = sample_sst_target<S>(search.rng, goal, sst_.goal_bias);
      b.seg.control = sample_control<S>(search.rng);
      b.seg.steps = static_cast<int>(search.rng.uniform_int(sst_.min_steps, sst_.max_steps));
    }
    // The witness search too, unless branch and bound will drop the edge anyway.
    const auto witness = [&](Explored& b) {
      if (!b.valid) return;
      b.cost = tree.node(b.parent).cost + b.seg.steps * S::kDt;
      if (b.cost < search.best_cost) b.witness = tree.find_witness(b.seg.end);
    };
    if constexpr (HasLaneStep<S> && HasGoalLanes<S>) {
      // Four propagations per register (propagate_lanes: the same states as one at a time).
      constexpr int L = simd::kLanes;
      pool.parallel_for((batch_.size() + L - 1) / L, [&](std::size_t g, int) {
        const int k0 = static_cast<int>(g) * L, k1 = std::min(n, k0 + L);
        LaneEdge<S> lanes[L];
        for (int k = k0; k < k1; ++k) {
          Explored& b = batch_[static_cast<std::size_t>(k)];
          b.parent = tree.best_near(b.sample);
          lanes[k - k0] = {tree.node(b.parent).x, b.seg.control, b.seg.steps, false};
        }
        propagate_lanes<S>(std::span<LaneEdge<S>>(lanes, static_cast<std::size_t>(k1 - k0)), world,
                           sst_.goal_check_steps ? &goal : nullptr);
        for (int k = k0; k < k1; ++k) {
          Explored& b = batch_[static_cast<std::size_t>(k)];
          const LaneEdge<S>& e = lanes[k - k0];
          b.valid = e.steps == b.seg.steps || e.reached;  // propagate_sst_edge's rule
          b.seg.steps = e.steps;
          b.seg.end = e.x;
          witness(b);
        }
      });
    } else {
      pool.parallel_for(batch_.size(), [&](std::size_t k, int) {
        Explored& b = batch_[k];
        b.parent = tree.best_near(b.sample);
        b.seg.end = tree.node(b.parent).x;
        b.valid = propagate_sst_edge<S>(b.seg.end, b.seg.control, b.seg.steps, world, goal,
                                        sst_.goal_check_steps);
        witness(b);
      });
    }
    for (const auto& b : batch_) tree.pin(b.parent);
    for (const auto& b : batch_) {
      if (stop) break;
      if (!b.valid || !(b.cost < search.best_cost)) continue;
      search.edge.assign(1, b.seg);
      if (search.accept(b.parent, b.seg.end, b.cost, it, stop, &b.witness) >= 0) grew_at_ = it;
    }
    for (const auto& b : batch_) tree.unpin(b.parent);
  }

 private:
  struct Explored {
    State sample;
    EdgeSegment<S> seg;  // seg.end: the propagated state
    int parent = -1;
    bool valid = false;
    double cost = 0;  // the parent's cost plus the edge's duration, when valid
    typename SstTree<S>::WitnessQuery witness;  // of seg.end, when valid
  };

  const MpnetSettings& settings_;
  SstSettings sst_;  // ExploreSettings::sst with SST's defaults filled in
  std::vector<Explored> batch_;
  std::int64_t grew_at_ = -1;      // the last iteration that added a node
  std::int64_t next_shrink_ = -1;  // the iteration of shrink_every's next shrink
};

}  // namespace mpcmpnet::mpnet_detail
