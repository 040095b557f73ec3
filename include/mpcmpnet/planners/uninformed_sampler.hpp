#pragma once
// Uninformed stand-ins for the networks: the ablation planners mpnet-tree-nolearn and
// mpnet-path-nolearn are MPC-MPNetTree / Path with the same settings and this sampler instead of
// the learned one, so comparing the two shows what the generator and discriminator contribute
// (docs/PLANNERS.md, "Ablations").
//   G → a uniform sample of the state space (the planners' goal bias applies as usual);
//   D → S::distance to the goal over a bound of how fast S::distance can change along any
//       trajectory: an estimate of time-to-go from the metric alone, below the true value.
#include <algorithm>
#include <cstdint>
#include <span>

#include "mpcmpnet/core/rng.hpp"
#include "mpcmpnet/planners/mpnet.hpp"
#include "mpcmpnet/propagate/propagate.hpp"
#include "mpcmpnet/systems/system.hpp"

namespace mpcmpnet {

// An upper bound of |d/dt S::distance(x(t), g)|: the largest distance one Euler step moves a
// state, per second, over seeded uniform states and controls (control corners included),
// doubled as a margin for the states not drawn. Computed once per system; deterministic.
template <System S>
double metric_rate_bound() {
  static const double bound = [] {
    Rng r(0x6d6574726963ULL);  // fixed: the bound is a property of the system
    double most = 0;
    for (int k = 0; k < 20000; ++k) {
      const typename S::State x = S::sample_state(r);
      typename S::Control u = sample_control<S>(r);
      if (k % 2 == 1)  // a corner of the control box
        for (int i = 0; i < S::kControlDim; ++i)
          u[i] = r.coin() ? S::kControlLo[i] : S::kControlHi[i];
      typename S::State y = x;
      euler_step<S>(y, u, S::kDt);
      most = std::max(most, S::distance(x, y) / S::kDt);
    }
    return 2 * most;
  }();
  return bound;
}

template <System S>
class UninformedSampler : public LearnedSampler<S> {
 public:
  using State = typename S::State;
  void sample(std::span<const State> x, const State&, std::span<State> out,
              std::uint64_t seed) override {
    Rng r(seed);
    for (std::size_t i = 0; i < x.size(); ++i) out[i] = S::sample_state(r);
  }
  void score(std::span<const State> x, const State& goal, std::span<double> out) override {
    const double rate = metric_rate_bound<S>();
    for (std::size_t i = 0; i < x.size(); ++i) out[i] = S::distance(x[i], goal) / rate;
  }
};

}  // namespace mpcmpnet
