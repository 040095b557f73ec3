#pragma once
// The SST-style search tree shared by SST, MPC-MPNetPath and MPC-MPNetTree: nodes with
// cost-from-root, edges that carry their controls, witnesses with one representative each
// (δ_drain), BestNear selection (δ_near) and pruning of inactive leaves.
// Li, Littlefield, Bekris, "Asymptotically optimal sampling-based kinodynamic planning",
// IJRR 2016.
#include <limits>
#include <span>
#include <vector>

#include "mpcmpnet/datastructures/nearest_neighbors.hpp"
#include "mpcmpnet/plan/plan.hpp"

namespace mpcmpnet {

template <System S>
struct EdgeSegment {
  typename S::Control control;
  int steps = 0;
  typename S::State end;  // state after the segment
  SegmentStage stage = SegmentStage::kSearch;
};

template <System S>
class SstTree {
 public:
  using State = typename S::State;
  using Segment = EdgeSegment<S>;

  struct Node {
    State x;
    int parent = -1;
    double cost = 0;     // time from the root, seconds
    int edge_begin = 0;  // segments_[edge_begin, edge_begin + edge_count) lead here
    int edge_count = 0;
    int children = 0;
    int pins = 0;        // > 0: may not be pruned (an edge of the current batch starts here)
    bool active = true;  // in the nearest-neighbour set (SST: representative of a witness)
    bool alive = true;   // still in the tree
  };

  SstTree(double delta_near, double delta_drain, double dt)
      : delta_near_(delta_near), delta_drain_(delta_drain), dt_(dt) {}

  // false: displaced representatives stay active and alive (OMPL 1.5's control::SST; SstSettings).
  void set_prune_displaced(bool prune) { prune_displaced_ = prune; }

  void reset(const State& root) {
    nodes_.clear();
    segments_.clear();
    active_.clear();
    witnesses_.clear();
    representative_.clear();
    alive_count_ = 0;
    Node n;
    n.x = root;
    nodes_.push_back(n);
    active_.insert(0, root);
    witnesses_.insert(0, root);
    representative_.push_back(0);
    alive_count_ = 1;
  }

  // BestNear: the active node of least cost within δ_near of x, else the nearest active node.
  // One index traversal (NearestNeighbors::least_key_within_or_nearest).
  int best_near(const State& x) const {
    return active_.least_key_within_or_nearest(x, delta_near_,
                                               [this](int id) { return nodes_[id].cost; });
  }

  int nearest_active(const State& x) const { return active_.nearest(x); }

  // New radii for the queries that follow (SST*, Li, Littlefield, Bekris 2016, shrinks them over
  // time). Both are read per query only: existing witnesses keep their representatives, and a
  // state farther than the new δ_drain from every witness becomes a new witness.
  void set_radii(double delta_near, double delta_drain) {
    delta_near_ = delta_near;
    delta_drain_ = delta_drain;
  }

  // The witness search of add_if_better (the nearest witness within δ_drain), run ahead of it:
  // read-only, so the queries of a batch run on the pool while the tree is not changed, and
  // add_if_better then only scans the witnesses created since.
  struct WitnessQuery {
    int witness = -1;  // −1: none within δ_drain
    double distance = 0;
    int witness_count = 0;  // witnesses when the query ran
  };
  WitnessQuery find_witness(const State& x) const {
    WitnessQuery q;
    q.witness_count = static_cast<int>(representative_.size());
    q.witness = witnesses_.nearest_within(x, delta_drain_, &q.distance);
    return q;
  }

  // SST's witness competition for a new state reached from `parent` through `edge`, ending in
  // x at `cost`. Returns the new node's id, or −1 when the witness's representative is
  // at least as cheap (the state is then discarded).
  int add_if_better(int parent, const State& x, double cost, std::span<const Segment> edge) {
    // Only a witness within δ_drain matters, so the search is bounded by it.
    return compete(witnesses_.nearest_within(x, delta_drain_), parent, x, cost, edge);
  }

  // The same with the witness search run earlier (find_witness, same radii): the same result.
  int add_if_better(int parent, const State& x, double cost, std::span<const Segment> edge,
                    const WitnessQuery& query) {
    return compete(witnesses_.nearest_within_update(x, delta_drain_, query.witness, query.distance,
                                                    query.witness_count),
                   parent, x, cost, edge);
  }

  void pin(int id) { ++nodes_[id].pins; }
  void unpin(int id) {
    if (--nodes_[id].pins == 0) prune_from(id);
  }

  // Segments from the root to node id, in order.
  std::vector<Segment> path_to(int id) const {
    std::vector<int> chain;
    for (int n = id; n > 0; n = nodes_[n].parent) chain.push_back(n);
    std::vector<Segment> out;
    for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
      const Node& n = nodes_[*it];
      out.insert(out.end(), segments_.begin() + n.edge_begin,
                 segments_.begin() + n.edge_begin + n.edge_count);
    }
    return out;
  }

  const Node& node(int id) const { return nodes_[id]; }
  // The segments of the edge that leads to node id (none for the root).
  std::span<const Segment> edge(int id) const {
    return {segments_.data() + nodes_[id].edge_begin,
            static_cast<std::size_t>(nodes_[id].edge_count)};
  }
  std::size_t alive_count() const { return alive_count_; }
  std::size_t active_count() const { return active_.size(); }
  std::size_t witness_count() const { return witnesses_.size(); }
  std::size_t created_count() const { return nodes_.size(); }
  int witness_representative(int witness) const { return representative_[witness]; }
  double delta_near() const { return delta_near_; }
  double delta_drain() const { return delta_drain_; }
  double dt() const { return dt_; }

 private:
  // add_if_better once the nearest witness within δ_drain is known (−1: none).
  int compete(int witness, int parent, const State& x, double cost, std::span<const Segment> edge) {
    int peer = -1;
    if (witness < 0) {
      witness = static_cast<int>(representative_.size());
      witnesses_.insert(witness, x);
      representative_.push_back(-1);
    } else {
      peer = representative_[witness];
      if (peer >= 0 && !(cost < nodes_[peer].cost)) return -1;
    }
    const int id = static_cast<int>(nodes_.size());
    Node n;
    n.x = x;
    n.parent = parent;
    n.cost = cost;
    n.edge_begin = static_cast<int>(segments_.size());
    n.edge_count = static_cast<int>(edge.size());
    segments_.insert(segments_.end(), edge.begin(), edge.end());
    nodes_.push_back(n);
    ++nodes_[parent].children;
    ++alive_count_;
    active_.insert(id, x);
    representative_[witness] = id;
    if (peer >= 0 && prune_displaced_) {
      nodes_[peer].active = false;
      active_.remove(peer);
      prune_from(peer);
    }
    return id;
  }

  // Removes inactive, unpinned leaves from `id` towards the root.
  void prune_from(int id) {
    while (id > 0) {
      Node& n = nodes_[id];
      if (!n.alive || n.active || n.children > 0 || n.pins > 0) return;
      n.alive = false;
      --alive_count_;
      const int parent = n.parent;
      --nodes_[parent].children;
      id = parent;
    }
  }

  double delta_near_, delta_drain_, dt_;
  std::vector<Node> nodes_;
  std::vector<Segment> segments_;
  NearestNeighbors<S> active_;
  NearestNeighbors<S> witnesses_;
  std::vector<int> representative_;  // witness → node id (−1 = none)
  std::size_t alive_count_ = 0;
  bool prune_displaced_ = true;
};

// Converts tree segments into plan segments (controls, durations, end states).
template <System S>
std::vector<PlanSegment> to_plan_segments(std::span<const EdgeSegment<S>> segs, double dt) {
  std::vector<PlanSegment> out;
  out.reserve(segs.size());
  for (const auto& s : segs) {
    PlanSegment p;
    p.control.assign(s.control.begin(), s.control.end());
    p.duration = s.steps * dt;
    p.state.assign(s.end.begin(), s.end.end());
    p.stage = s.stage;
    out.push_back(std::move(p));
  }
  return out;
}

// The nodes still in the tree, in creation order (so a parent comes before its children), as
// the plan file's search tree.
template <System S>
PlanTree export_tree(const SstTree<S>& tree) {
  PlanTree out;
  std::vector<int> index(tree.created_count(), -1);
  for (std::size_t id = 0; id < tree.created_count(); ++id) {
    const auto& n = tree.node(static_cast<int>(id));
    if (!n.alive) continue;
    index[id] = static_cast<int>(out.nodes.size());
    PlanTreeNode p;
    p.parent = n.parent < 0 ? -1 : index[n.parent];
    p.cost = n.cost;
    p.state.assign(n.x.begin(), n.x.end());
    p.edge = to_plan_segments<S>(tree.edge(static_cast<int>(id)), tree.dt());
    out.nodes.push_back(std::move(p));
  }
  return out;
}

// Seconds of a path's duration made in each stage (PlannerStats::first_solution_stage_time).
template <System S>
std::array<double, kSegmentStages> stage_time(std::span<const EdgeSegment<S>> segs) {
  std::array<double, kSegmentStages> t{};
  for (const auto& s : segs) t[static_cast<int>(s.stage)] += s.steps * S::kDt;
  return t;
}

}  // namespace mpcmpnet
