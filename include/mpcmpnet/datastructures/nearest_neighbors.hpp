#pragma once
// Exact nearest-neighbour and radius queries under a system's own metric, over a dynamic set
// of states (insert, remove). A nanoflann k-d tree indexes each state's embedding S::embed,
// whose Euclidean distance is a lower bound of S::distance; candidates from the tree are then
// filtered with the true metric, so results equal brute force.
//
// Layout (Bentley & Saxe's logarithmic method): the first `built_` slots are covered by a few
// static k-d trees over contiguous slot ranges whose sizes shrink geometrically towards the end,
// the rest (in insertion order) form a short buffer scanned linearly. A full buffer becomes a
// tree, merged with the trailing trees up to kMergeRatio times its size, so each point is
// rebuilt O(log n) times and a query visits O(log n) trees plus ≤ kBufferMin points — never a
// linear scan over a fraction of the set (which an earlier single-tree layout did, up to n/4
// points per query). Each tree's range is kept in its leaf order, so a leaf is contiguous in
// memory. Removed points are skipped until they outnumber the live ones, then everything is
// compacted into one tree.
#include <nanoflann.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "mpcmpnet/systems/system.hpp"

namespace mpcmpnet {

template <System S>
class NearestNeighbors {
 public:
  using State = typename S::State;
  static constexpr int kDim = S::kEmbedDim;

  NearestNeighbors() { reset_index(); }

  void clear() {
    points_.clear();
    states_.clear();
    ids_.clear();
    slot_of_id_.clear();
    live_ = 0;
    dead_ = 0;
    reset_index();
  }

  std::size_t size() const { return live_; }

  // `id` is the caller's handle (e.g. a tree node index), non-negative.
  void insert(int id, const State& x) {
    if (static_cast<std::size_t>(id) >= slot_of_id_.size()) slot_of_id_.resize(id + 1, -1);
    const std::size_t slot = points_.size();
    slot_of_id_[id] = static_cast<int>(slot);
    const std::array<double, kDim> e = embedding(x);
    points_.push_back(e);
    states_.push_back(x);
    ids_.push_back(id);
    ++live_;
    if (points_.size() - built_ >= kBufferMin) absorb_buffer();
  }

  void remove(int id) {
    if (id < 0 || static_cast<std::size_t>(id) >= slot_of_id_.size() || slot_of_id_[id] < 0) return;
    ids_[slot_of_id_[id]] = -1;  // result sets skip removed slots
    slot_of_id_[id] = -1;
    --live_;
    ++dead_;
    if (dead_ > 256 && dead_ > live_) rebuild();
  }

  // Nearest live id (ties: smallest id), or -1 when empty. `distance` receives its distance.
  // One k-d tree traversal whose pruning radius is the best TRUE distance found so far: since
  // embedded distances are lower bounds, nothing closer can be pruned.
  int nearest(const State& x, double* distance = nullptr) const {
    return nearest_within(x, std::numeric_limits<double>::infinity(), distance);
  }

  // The nearest live id among those with S::distance ≤ radius (ties: smallest id), or -1 when
  // none is that close. Equals nearest() whenever nearest() is within radius, but the traversal
  // prunes with the radius from the start: SST's witness lookup only needs the nearest witness
  // within δ_drain, and most new states have none.
  int nearest_within(const State& x, double radius, double* distance = nullptr) const {
    if (live_ == 0) return -1;
    const std::array<double, kDim> e = embedding(x);
    NearestResult r{this, &x, radius, inflate(radius)};
    search(r, e);
    if (distance) *distance = r.best_d;
    return r.best_id;
  }

  // A nearest_within(x, radius) answer (`id`, `distance`; id −1 = none within radius) brought
  // up to date with the ids ≥ first_new_id, when those are the only changes to the set since it
  // was computed: the answer nearest_within would give now. A linear scan of the new ids, for a
  // query run in parallel before a few serial insertions (SstTree::add_if_better).
  int nearest_within_update(const State& x, double radius, int id, double distance,
                            int first_new_id, double* updated_distance = nullptr) const {
    const double best = id >= 0 ? distance : radius;
    NearestResult r{this, &x, best, inflate(best), id};
    if (first_new_id < static_cast<int>(slot_of_id_.size())) {
      const std::array<double, kDim> e = embedding(x);
      for (int i = std::max(first_new_id, 0); i < static_cast<int>(slot_of_id_.size()); ++i) {
        const int slot = slot_of_id_[i];
        if (slot < 0) continue;
        const double d2 = embedded_d2(static_cast<std::size_t>(slot), e);
        if (d2 <= r.worstDist()) r.addPoint(d2, static_cast<std::size_t>(slot));
      }
    }
    if (updated_distance) *updated_distance = r.best_d;
    return r.best_id;
  }

  // SST's BestNear in one traversal: among live states within radius the one of least key(id)
  // (ties: smallest id); when none is within radius, the nearest (ties: smallest id). Same
  // answer as within() followed by nearest(), whose second traversal it saves.
  template <class Key>
  int least_key_within_or_nearest(const State& x, double radius, Key&& key) const {
    if (live_ == 0) return -1;
    const std::array<double, kDim> e = embedding(x);
    BestNearResult<Key> r{this, &x, radius, inflate(radius), key};
    search(r, e);
    return r.within_id >= 0 ? r.within_id : r.near.best_id;
  }

  // Calls visit(id, distance) for every live state with S::distance(x, ·) ≤ radius.
  template <class Visit>
  void within(const State& x, double radius, Visit&& visit) const {
    if (live_ == 0) return;
    const std::array<double, kDim> e = embedding(x);
    WithinResult<Visit> r{this, &x, radius, inflate(radius), visit};
    search(r, e);
  }

  const State& state_of(int id) const { return states_[slot_of_id_[id]]; }

 private:
  static constexpr std::size_t kBufferMin = 32;
  // A new tree absorbs trailing trees up to this many times its size. 1 is the binary counter
  // (≈ log₂(n/32)/2 trees on average); 4 keeps fewer, larger trees for 1.8× the rebuild work,
  // which pays because queries outnumber insertions (SST: two queries per iteration, at most one
  // insertion); docs/PLANNERS.md has the measurement.
  static constexpr std::size_t kMergeRatio = 4;

  // One static tree over points [begin, begin + count).
  struct Dataset {
    const std::vector<std::array<double, kDim>>* points;
    std::size_t begin = 0, count = 0;
    std::size_t kdtree_get_point_count() const { return count; }
    double kdtree_get_pt(std::size_t i, std::size_t d) const { return (*points)[begin + i][d]; }
    template <class BBox>
    bool kdtree_get_bbox(BBox&) const {
      return false;
    }
  };
  using Index = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Dataset>,
                                                    Dataset, kDim, std::size_t>;
  struct Level {
    Dataset data;  // the index keeps a reference: a Level never moves (held by unique_ptr)
    std::unique_ptr<Index> index;
  };

  // Forwards a tree's local indices to slots, sharing the caller's pruning bound.
  template <class Result>
  struct Offset {
    using DistanceType = double;
    using IndexType = std::size_t;
    Result& r;
    std::size_t begin;
    void init() {}
    std::size_t size() const { return r.size(); }
    bool full() const { return r.full(); }
    double worstDist() const { return r.worstDist(); }
    bool addPoint(double d2, std::size_t i) { return r.addPoint(d2, begin + i); }
  };

  // Every tree, then the buffer: every live candidate reaches `r.addPoint` unless pruned by
  // the current bound (which only shrinks, so later trees prune with what earlier ones found).
  template <class Result>
  void search(Result& r, const std::array<double, kDim>& e) const {
    for (const auto& level : levels_) {
      Offset<Result> o{r, level->data.begin};
      level->index->findNeighbors(o, e.data(), nanoflann::SearchParams(32, 0.0, false));
    }
    for (std::size_t slot = built_; slot < points_.size(); ++slot) {
      if (ids_[slot] < 0) continue;
      const double d2 = embedded_d2(slot, e);
      if (d2 <= r.worstDist()) r.addPoint(d2, slot);
    }
  }

  // One out-of-line copy of the embedding for stored points and queries alike: inlined into
  // different callers, GCC may turn an embedding's sin and cos into one sincos call in some of
  // them and not in others, and the two can round differently — then a linear scan and a tree
  // query would see different distances to the same state.
  [[gnu::noinline]] static std::array<double, kDim> embedding(const State& x) {
    std::array<double, kDim> e;
    S::embed(x, e.data());
    return e;
  }

  // Squared embedded distance of a slot's point to e, summed in nanoflann's L2 order so a
  // linear scan rounds like the trees.
  double embedded_d2(std::size_t slot, const std::array<double, kDim>& e) const {
    double d2 = 0;
    for (int k = 0; k < kDim; ++k) d2 += (points_[slot][k] - e[k]) * (points_[slot][k] - e[k]);
    return d2;
  }

  // Squared embedded radius for a true radius, slightly inflated so floating-point rounding
  // never prunes a state that the true metric accepts.
  static double inflate(double radius) { return radius * radius * (1.0 + 1e-9) + 1e-12; }

  // The metric for a candidate whose embedded squared distance is d2.
  double true_distance(const State& x, std::size_t slot, double d2, double bound) const {
    if constexpr (requires { requires S::kEmbedDistanceIsExact; })
      return std::sqrt(d2);  // the embedding is the metric (e.g. a tip position)
    else if constexpr (requires { S::distance_within(x, x, bound); })
      return S::distance_within(x, states_[slot], bound);  // skips costly terms beyond bound
    else
      return S::distance(x, states_[slot]);
  }

  // nanoflann result sets: addPoint(embedded d², slot) sees every unpruned candidate;
  // worstDist() is the squared pruning radius.
  // best_d starts at the search radius (∞ for nearest()), which counts as within.
  struct NearestResult {
    using DistanceType = double;
    using IndexType = std::size_t;
    const NearestNeighbors* self;
    const State* x;
    double best_d;
    double best_d2;
    int best_id = -1;
    void init() {}
    std::size_t size() const { return best_id >= 0 ? 1 : 0; }
    bool full() const { return best_id >= 0; }
    double worstDist() const { return best_d2; }
    bool addPoint(double d2, std::size_t slot) {
      const int id = self->ids_[slot];
      if (id < 0) return true;  // removed
      offer(self->true_distance(*x, slot, d2, best_d), id);
      return true;
    }
    // Keeps (d, id) when it is closer than the best so far, or as close with a smaller id.
    void offer(double d, int id) {
      if (d < best_d || (d == best_d && d < std::numeric_limits<double>::infinity() &&
                         (best_id < 0 || id < best_id))) {
        best_d = d;
        best_id = id;
        best_d2 = inflate(d);
      }
    }
  };
  template <class Key>
  struct BestNearResult {
    using DistanceType = double;
    using IndexType = std::size_t;
    const NearestNeighbors* self;
    const State* x;
    double radius, radius2;
    Key& key;
    double within_key = std::numeric_limits<double>::infinity();
    int within_id = -1;
    NearestResult near{self, x, std::numeric_limits<double>::infinity(),
                       std::numeric_limits<double>::infinity()};
    void init() {}
    std::size_t size() const { return 0; }
    bool full() const { return true; }
    // Until a state within radius is found the nearest one is still wanted, so the bound is the
    // larger of the radius and the best distance so far; afterwards it is the radius.
    double worstDist() const { return within_id >= 0 ? radius2 : std::max(radius2, near.best_d2); }
    bool addPoint(double d2, std::size_t slot) {
      const int id = self->ids_[slot];
      if (id < 0) return true;  // removed
      const double d = self->true_distance(*x, slot, d2, std::max(radius, near.best_d));
      if (d <= radius) {
        const double k = key(id);
        if (k < within_key || (k == within_key && id < within_id)) {
          within_key = k;
          within_id = id;
        }
      }
      near.offer(d, id);
      return true;
    }
  };
  template <class Visit>
  struct WithinResult {
    using DistanceType = double;
    using IndexType = std::size_t;
    const NearestNeighbors* self;
    const State* x;
    double radius, radius2;
    Visit& visit;
    void init() {}
    std::size_t size() const { return 0; }
    bool full() const { return true; }
    double worstDist() const { return radius2; }
    bool addPoint(double d2, std::size_t slot) {
      if (self->ids_[slot] < 0) return true;  // removed
      const double d = self->true_distance(*x, slot, d2, radius);
      if (d <= radius) visit(self->ids_[slot], d);
      return true;
    }
  };

  void reset_index() {
    levels_.clear();
    built_ = 0;
  }

  // Turns points [begin, points_.size()) into one tree.
  void add_level(std::size_t begin) {
    auto level = std::make_unique<Level>();
    level->data.points = &points_;
    level->data.begin = begin;
    level->data.count = points_.size() - begin;
    level->index =
        std::make_unique<Index>(kDim, level->data, nanoflann::KDTreeSingleIndexAdaptorParams(16));
    level->index->buildIndex();
    to_leaf_order(begin, level->index->vAcc);
    levels_.push_back(std::move(level));
    built_ = points_.size();
  }

  // Moves slots [begin, begin + order.size()) into the tree's leaf order (slot begin + i takes
  // the point the tree calls order[i]) and makes the tree's permutation the identity. A leaf's
  // candidates are then contiguous, so a query reads memory sequentially instead of touching one
  // cache line per candidate in three arrays. Results are unchanged: ties go by id, not slot.
  template <class Order>
  void to_leaf_order(std::size_t begin, Order& order) {
    const std::size_t n = order.size();
    scratch_points_.resize(n);
    scratch_states_.resize(n);
    scratch_ids_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      scratch_points_[i] = points_[begin + order[i]];
      scratch_states_[i] = states_[begin + order[i]];
      scratch_ids_[i] = ids_[begin + order[i]];
    }
    for (std::size_t i = 0; i < n; ++i) {
      points_[begin + i] = scratch_points_[i];
      states_[begin + i] = scratch_states_[i];
      ids_[begin + i] = scratch_ids_[i];
      if (scratch_ids_[i] >= 0) slot_of_id_[scratch_ids_[i]] = static_cast<int>(begin + i);
      order[i] = i;
    }
  }

  // The buffer becomes a tree, merged with every trailing tree up to kMergeRatio times as large.
  void absorb_buffer() {
    std::size_t begin = built_;
    while (!levels_.empty() &&
           levels_.back()->data.count <= kMergeRatio * (points_.size() - begin)) {
      begin = levels_.back()->data.begin;
      levels_.pop_back();
    }
    add_level(begin);
  }

  // Compacts away removed points: slots are renumbered in id order of insertion.
  void rebuild() {
    std::vector<std::array<double, kDim>> points;
    std::vector<State> states;
    std::vector<int> ids;
    points.reserve(live_);
    states.reserve(live_);
    ids.reserve(live_);
    for (std::size_t s = 0; s < ids_.size(); ++s) {
      if (ids_[s] < 0) continue;
      slot_of_id_[ids_[s]] = static_cast<int>(points.size());
      points.push_back(points_[s]);
      states.push_back(states_[s]);
      ids.push_back(ids_[s]);
    }
    points_.swap(points);
    states_.swap(states);
    ids_.swap(ids);
    dead_ = 0;
    reset_index();
    if (!points_.empty()) add_level(0);
  }

  std::vector<std::array<double, kDim>> points_;
  std::vector<State> states_;
  std::vector<int> ids_;                                  // slot → id (−1 = removed)
  std::vector<int> slot_of_id_;                           // id → slot (−1 = not present)
  std::size_t live_ = 0, dead_ = 0, built_ = 0;           // built_: slots covered by levels_
  std::vector<std::unique_ptr<Level>> levels_;            // contiguous ranges, oldest first
  std::vector<std::array<double, kDim>> scratch_points_;  // to_leaf_order's buffers
  std::vector<State> scratch_states_;
  std::vector<int> scratch_ids_;
};

}  // namespace mpcmpnet
