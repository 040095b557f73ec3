#pragma once
// Exact nearest-neighbour and radius queries under a system's own metric, over a dynamic set
// of states (insert, remove). A nanoflann k-d tree indexes each state's embedding S::embed,
// whose Euclidean distance is a lower bound of S::distance; candidates from the tree are then
// filtered with the true metric, so results equal brute force. Removed points are dropped
// lazily and the tree is rebuilt when they outnumber the live ones.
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
    index_->addPoints(slot, slot);
  }

  void remove(int id) {
    if (id < 0 || static_cast<std::size_t>(id) >= slot_of_id_.size() || slot_of_id_[id] < 0) return;
    index_->removePoint(static_cast<std::size_t>(slot_of_id_[id]));
    ids_[slot_of_id_[id]] = -1;
    slot_of_id_[id] = -1;
    --live_;
    ++dead_;
    if (dead_ > 256 && dead_ > live_) rebuild();
  }

  // Nearest live id (ties: smallest id), or -1 when empty. `distance` receives its distance.
  int nearest(const State& x, double* distance = nullptr) const {
    if (live_ == 0) return -1;
    std::array<double, kDim> e;
    S::embed(x, e.data());
    // The true distance of the few embedded nearest bounds the true nearest distance from
    // above; every state within that distance has its embedding within it too. Taking the
    // best of several embedded neighbours keeps that bound (and the scan below) tight when
    // the embedding is loose (the quadrotor's sum of norms).
    constexpr std::size_t kProbe = kDim > 4 ? 8 : 1;
    std::size_t slots[kProbe];
    double d2s[kProbe];
    nanoflann::KNNResultSet<double, std::size_t> knn(kProbe);
    knn.init(slots, d2s);
    index_->findNeighbors(knn, e.data(), nanoflann::SearchParams(32, 0.0, false));
    std::size_t slot = slots[0];
    double bound = S::distance(x, states_[slot]);
    for (std::size_t k = 1; k < knn.size(); ++k) {
      const double d = S::distance(x, states_[slots[k]]);
      if (d < bound || (d == bound && ids_[slots[k]] < ids_[slot])) bound = d, slot = slots[k];
    }
    int best = ids_[slot];
    double best_d = bound;
    scan_within(e, x, bound, [&](int id, double d) {
      if (d < best_d || (d == best_d && id < best)) {
        best = id;
        best_d = d;
      }
    });
    if (distance) *distance = best_d;
    return best;
  }

  // Calls visit(id, distance) for every live state with S::distance(x, ·) ≤ radius.
  template <class Visit>
  void within(const State& x, double radius, Visit&& visit) const {
    if (live_ == 0) return;
    std::array<double, kDim> e;
    S::embed(x, e.data());
    scan_within(e, x, radius, visit);
  }

  const State& state_of(int id) const { return states_[slot_of_id_[id]]; }

 private:
  struct Dataset {
    const std::vector<std::array<double, kDim>>* points;
    std::size_t kdtree_get_point_count() const { return points->size(); }
    double kdtree_get_pt(std::size_t i, std::size_t d) const { return (*points)[i][d]; }
    template <class BBox>
    bool kdtree_get_bbox(BBox&) const {
      return false;
    }
  };
  using Index = nanoflann::KDTreeSingleIndexDynamicAdaptor<
      nanoflann::L2_Simple_Adaptor<double, Dataset>, Dataset, kDim, std::size_t>;

  template <class Visit>
  void scan_within(const std::array<double, kDim>& e, const State& x, double radius,
                   Visit&& visit) const {
    // Squared embedded radius, slightly inflated so floating-point rounding never drops a
    // state that the true metric accepts.
    const double r2 = radius * radius * (1.0 + 1e-9) + 1e-12;
    scratch_.clear();
    nanoflann::RadiusResultSet<double, std::size_t> rs(r2, scratch_);
    index_->findNeighbors(rs, e.data(), nanoflann::SearchParams(32, 0.0, false));
    for (const auto& [slot, d2] : scratch_) {
      if constexpr (requires { S::distance_within(x, x, radius); }) {
        const double d = S::distance_within(x, states_[slot], radius);  // skips costly terms
        if (d <= radius) visit(ids_[slot], d);
      } else {
        const double d = S::distance(x, states_[slot]);
        if (d <= radius) visit(ids_[slot], d);
      }
    }
  }

  void reset_index() {
    dataset_.points = &points_;
    index_ = std::make_unique<Index>(kDim, dataset_, nanoflann::KDTreeSingleIndexAdaptorParams(16),
                                     std::size_t{1} << 26);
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
    if (!points_.empty()) index_->addPoints(0, points_.size() - 1);
  }

  std::vector<std::array<double, kDim>> points_;
  std::vector<State> states_;
  std::vector<int> ids_;         // slot → id (−1 = removed)
  std::vector<int> slot_of_id_;  // id → slot (−1 = not present)
  std::size_t live_ = 0, dead_ = 0;
  Dataset dataset_;
  std::unique_ptr<Index> index_;
  mutable std::vector<std::pair<std::size_t, double>> scratch_;
};

}  // namespace mpcmpnet
