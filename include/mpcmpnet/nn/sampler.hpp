#pragma once
// The trained networks as the planners' LearnedSampler (torch-free: NeuralModels is pimpl).
#include <span>

#include "mpcmpnet/nn/models.hpp"
#include "mpcmpnet/planners/mpnet.hpp"

namespace mpcmpnet {

template <System S>
class NeuralSampler final : public LearnedSampler<S> {
 public:
  using State = typename S::State;
  explicit NeuralSampler(NeuralModels& m) : models_(m) {}
  void sample(std::span<const State> x, const State& goal, std::span<State> out,
              std::uint64_t seed) override {
    models_.sample_next(x.data()->data(), static_cast<int>(x.size()), goal.data(),
                        out.data()->data(), seed);
  }
  void score(std::span<const State> x, const State& goal, std::span<double> out) override {
    models_.score(x.data()->data(), static_cast<int>(x.size()), goal.data(), out.data());
  }
  bool has_controller() const override { return models_.has_controller(); }
  void sample_controls(std::span<const State> x, const State& goal,
                       std::span<typename S::Control> u, std::span<int> steps,
                       std::uint64_t seed) override {
    models_.sample_controls(x.data()->data(), static_cast<int>(x.size()), goal.data(),
                            u.data()->data(), steps.data(), seed);
  }
  void sample_controls_towards(std::span<const State> x, std::span<const State> goals,
                               std::span<typename S::Control> u, std::span<int> steps,
                               std::uint64_t seed) override {
    models_.sample_controls_towards(x.data()->data(), goals.data()->data(),
                                    static_cast<int>(x.size()), u.data()->data(), steps.data(),
                                    seed);
  }

 private:
  NeuralModels& models_;
};

}  // namespace mpcmpnet
