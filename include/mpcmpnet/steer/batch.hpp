#pragma once
// Many steering problems at once over a thread pool (cem_steer, random_shooting).
#include <span>
#include <string>
#include <vector>

#include "mpcmpnet/core/thread_pool.hpp"
#include "mpcmpnet/steer/cem.hpp"

namespace mpcmpnet {

// ---- batches ----------------------------------------------------------------------------------

// Steers many (start, target) pairs over a thread pool. Pair i uses Rng(steer_pair_seed(seed, i)),
// so results equal one-by-one calls with that stream and do not depend on the thread count.
// Holds one scratch per pool worker; reuse the object (and `out`) across calls.
template <System S>
class BatchSteer {
 public:
  explicit BatchSteer(ThreadPool& pool)
      : pool_(pool), scratch_(static_cast<std::size_t>(pool.size())) {}

  void cem(const World& w, std::span<const typename S::State> starts,
           std::span<const typename S::State> targets, const CemSettings& c, std::uint64_t seed,
           std::vector<SteerEdge<S>>& out) {
    run(starts, targets, out, [&](std::size_t i, SteerScratch<S>& sc, SteerEdge<S>& e) {
      Rng rng(steer_pair_seed(seed, i));
      cem_steer<S>(w, starts[i], targets[i], c, rng, sc, e);
    });
  }

  void shoot(const World& w, std::span<const typename S::State> starts,
             std::span<const typename S::State> targets, const CemSettings& c, int n_rollouts,
             std::uint64_t seed, std::vector<SteerEdge<S>>& out) {
    run(starts, targets, out, [&](std::size_t i, SteerScratch<S>& sc, SteerEdge<S>& e) {
      Rng rng(steer_pair_seed(seed, i));
      random_shooting<S>(w, starts[i], targets[i], c, n_rollouts, rng, sc, e);
    });
  }

  ThreadPool& pool() { return pool_; }

 private:
  template <class F>
  void run(std::span<const typename S::State> starts, std::span<const typename S::State> targets,
           std::vector<SteerEdge<S>>& out, F&& f) {
    if (starts.size() != targets.size())
      fail("steer batch", "starts and targets differ in length (" + std::to_string(starts.size()) +
                              " vs " + std::to_string(targets.size()) + ")");
    out.resize(starts.size());
    pool_.parallel_for(starts.size(), [&](std::size_t i, int worker) {
      f(i, scratch_[static_cast<std::size_t>(worker)], out[i]);
    });
  }

  ThreadPool& pool_;
  std::vector<SteerScratch<S>> scratch_;
};

}  // namespace mpcmpnet
