#pragma once
// Exact nearest-neighbour and radius queries under a system's own metric, over a dynamic set
// of states (insert, remove). A nanoflann k-d tree indexes each state's embedding S::embed,
// whose Euclidean distance is a lower bound of S::distance; candidates from the tree are then
// filtered with the true metric, so results equal brute force. Layout: one static k-d tree
// over the first `built_` points plus a short buffer of newer points scanned linearly; the
// tree is rebuilt (without removed points) when the buffer outgrows a quarter of it, which
// costs O(log n) amortised per insertion and keeps every query to a single tree traversal.
#include <nanoflann.hpp>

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
    std::array<double, kDim> e;
    S::embed(x, e.data());
    points_.push_back(e);
    states_.push_back(x);
    ids_.push_back(id);
    ++live_;
    if (points_.size() - built_ > std::max<std::size_t>(kBufferMin, built_ / 4)) rebuild();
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
    if (live_ == 0) return -1;
    std::array<double, kDim> e;
    S::embed(x, e.data());
    NearestResult r{this, &x};
    search(r, e);
    if (distance) *distance = r.best_d;
    return r.best_id;
  }

  // Calls visit(id, distance) for every live state with S::distance(x, ·) ≤ radius.
  template <class Visit>
  void within(const State& x, double radius, Visit&& visit) const {
    if (live_ == 0) return;
    std::array<double, kDim> e;
    S::embed(x, e.data());
    WithinResult<Visit> r{this, &x, radius, inflate(radius), visit};
    search(r, e);
  }

  const State& state_of(int id) const { return states_[slot_of_id_[id]]; }

 private:
  static constexpr std::size_t kBufferMin = 32;

  struct Dataset {
    const std::vector<std::array<double, kDim>>* points;
    const std::size_t* built;  // the tree indexes points [0, *built)
    std::size_t kdtree_get_point_count() const { return *built; }
    double kdtree_get_pt(std::size_t i, std::size_t d) const { return (*points)[i][d]; }
    template <class BBox>
    bool kdtree_get_bbox(BBox&) const {
      return false;
    }
  };
  using Index = nanoflann::KDTreeSingleIndexAdaptor<
      nanoflann::L2_Simple_Adaptor<double, Dataset>, Dataset, kDim, std::size_t>;

  // The tree, then the buffer: every live candidate reaches `r.addPoint` unless pruned by
  // the current bound.
  template <class Result>
  void search(Result& r, const std::array<double, kDim>& e) const {
    if (built_ > 0) index_->findNeighbors(r, e.data(), nanoflann::SearchParams(32, 0.0, false));
    for (std::size_t slot = built_; slot < points_.size(); ++slot) {
      if (ids_[slot] < 0) continue;
      double d2 = 0;
      for (int k = 0; k < kDim; ++k) d2 += (points_[slot][k] - e[k]) * (points_[slot][k] - e[k]);
      if (d2 <= r.worstDist()) r.addPoint(d2, slot);
    }
  }

  // Squared embedded radius for a true radius, slightly inflated so floating-point rounding
  // never prunes a state that the true metric accepts.
  static double inflate(double radius) { return radius * radius * (1.0 + 1e-9) + 1e-12; }

  double true_distance(const State& x, std::size_t slot, double bound) const {
    if constexpr (requires { S::distance_within(x, x, bound); })
      return S::distance_within(x, states_[slot], bound);  // skips costly terms beyond bound
    else
      return S::distance(x, states_[slot]);
  }

  // nanoflann result sets: addPoint(embedded d², slot) sees every unpruned candidate;
  // worstDist() is the squared pruning radius.
  struct NearestResult {
    using DistanceType = double;
    using IndexType = std::size_t;
    const NearestNeighbors* self;
    const State* x;
    double best_d = std::numeric_limits<double>::infinity();
    double best_d2 = std::numeric_limits<double>::infinity();
    int best_id = -1;
    void init() {}
    std::size_t size() const { return best_id >= 0 ? 1 : 0; }
    bool full() const { return best_id >= 0; }
    double worstDist() const { return best_d2; }
    bool addPoint(double, std::size_t slot) {
      const int id = self->ids_[slot];
      if (id < 0) return true;  // removed
      const double d = self->true_distance(*x, slot, best_d);
      if (d < best_d || (d == best_d && id < best_id)) {
        best_d = d;
        best_id = id;
        best_d2 = inflate(d);
      }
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
    bool addPoint(double, std::size_t slot) {
      if (self->ids_[slot] < 0) return true;  // removed
      const double d = self->true_distance(*x, slot, radius);
      if (d <= radius) visit(self->ids_[slot], d);
      return true;
    }
  };

  void reset_index() {
    dataset_.points = &points_;
    dataset_.built = &built_;
    built_ = 0;
    index_ = std::make_unique<Index>(kDim, dataset_, nanoflann::KDTreeSingleIndexAdaptorParams(16));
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
    built_ = points_.size();
    if (built_ > 0) index_->buildIndex();
  }

  std::vector<std::array<double, kDim>> points_;
  std::vector<State> states_;
  std::vector<int> ids_;         // slot → id (−1 = removed)
  std::vector<int> slot_of_id_;  // id → slot (−1 = not present)
  std::size_t live_ = 0, dead_ = 0, built_ = 0;
  Dataset dataset_;
  std::unique_ptr<Index> index_;
};

}  // namespace mpcmpnet
