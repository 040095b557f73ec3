#pragma once
// The MPC-MPNet networks, planned with without libtorch: encoder on the voxel grid, generator G
// (dropout kept on when sampling: it is G's randomness), discriminator D (time-to-go, no
// dropout); docs/NETWORKS.md. This library (mpcmpnet::nn) reads model folders whose weights are
// a safetensors file and computes the networks itself; a program linked with mpcmpnet::torch
// (include/mpcmpnet/nn/torch.hpp) also trains, reads libtorch weights (weights.pt) and
// TorchScript modules, and exports.
// Callers pass and receive REAL states; normalisation (docs/SYSTEMS.md, Network inputs) happens
// inside, and outputs are projected with S::project (angles wrapped, quaternion unit).
// docs/NETWORKS.md has the file formats.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mpcmpnet/core/io.hpp"
#include "mpcmpnet/world/world.hpp"

namespace mpcmpnet {

inline constexpr const char* kModelFormat = "mpcmpnet-model-v1";
inline constexpr const char* kWeightsFile = "weights.safetensors";  // core/weights.hpp

// Default architecture of a system (docs/NETWORKS.md) as JSON; `overrides` is merged on top
// (JSON merge-patch: {"generator":{"hidden":[64,32]}} replaces just that list).
Json default_architecture(const std::string& system);
Json resolve_architecture(const std::string& system, const Json& overrides);
// `overrides` on top of a resolved architecture `base` (a part "controller" starts from the
// generator's MLP with one head and no step prediction); errors name "architecture".
Json merge_architecture(Json base, const Json& overrides);

// Not thread-safe: a model holds its world encoding and inference scratch; use one per thread.
class NeuralModels {
 public:
  // `path`: a model folder (model.json + weights.safetensors; with mpcmpnet::torch also
  // weights.pt, or model.json naming a TorchScript module), or (with mpcmpnet::torch) a
  // TorchScript file (.pt / .ts) with methods encode/generate/score (see docs/NETWORKS.md).
  // Checks the model fits `system` (state dim, voxel shape, normalisation) and fails with an
  // mpcmpnet::Error naming the file and what does not match.
  static NeuralModels load(const std::string& path, const std::string& system);
  // Randomly initialised networks (tests, benchmarks); the seed fixes the weights. Defined
  // in mpcmpnet::torch (libtorch's initialisation).
  static NeuralModels create_untrained(const std::string& system,
                                       const Json& architecture_overrides = {},
                                       std::uint64_t seed = 1);
  NeuralModels(NeuralModels&&) noexcept;
  NeuralModels& operator=(NeuralModels&&) noexcept;
  ~NeuralModels();

  const std::string& system() const;
  int state_dim() const;
  std::size_t voxel_cells() const;
  const Json& metadata() const;  // model.json contents
  bool is_torchscript() const;
  // Inference without libtorch (src/nn/inference.hpp): on for every model but TorchScript
  // modules, 3–5× faster than libtorch at the planners' batch sizes; outputs equal libtorch's
  // to float rounding, dropout masks the same for the same seed. Off (needs mpcmpnet::torch):
  // every call goes through libtorch (tests and nn-bench compare the two).
  bool fast_inference() const;
  void set_fast_inference(bool on);

  // Encodes the world once; later calls use the cached encoding. Layout of world/voxel.hpp.
  void set_world(const std::vector<float>& voxels);
  void set_world(const World& w);  // rasterised over the system's workspace

  // G: n states (n × state_dim, row-major), one goal → n next states in `out`, dropout on with
  // a mask drawn from our own RNG: deterministic given `seed`.
  void sample_next(const double* states, int n, const double* goal, double* out,
                   std::uint64_t seed);
  // G with dropout off (its mean prediction).
  void predict_next(const double* states, int n, const double* goal, double* out);
  // The controller C (a model whose architecture has a "controller" part; docs/NETWORKS.md):
  // for n states and one goal, n controls (n × control_dim, within the bounds) and how many
  // integration steps to hold each (1 … the system's longest SST edge). Sampled with dropout
  // and a head drawn per row (deterministic given `seed`), or its most probable head's mean.
  bool has_controller() const;
  int control_dim() const;
  void sample_controls(const double* states, int n, const double* goal, double* u, int* steps,
                       std::uint64_t seed);
  void predict_controls(const double* states, int n, const double* goal, double* u, int* steps);
  // The same with a goal per state (goals: n × state_dim), e.g. G's targets: C as a steer.
  void sample_controls_towards(const double* states, const double* goals, int n, double* u,
                               int* steps, std::uint64_t seed);
  // D: predicted time-to-go (s) of each state to the goal.
  void score(const double* states, int n, const double* goal, double* out_time_to_go);

  // Native models only: model.json + weights.safetensors into `dir` (atomic writes).
  void save(const std::string& dir, const Json& extra_metadata = {}) const;
  // Native models only, needs mpcmpnet::torch: a TorchScript module with the same inputs/outputs,
  // made in C++ (methods encode, generate, score; see docs/NETWORKS.md). dropout_p < 0: the model's
  // own. carry_native: the file also describes this model (an extra file), and load() then rebuilds
  // the native model from it, which plans exactly as this one (`mpcmpnet export`); without it
  // the file loads as a TorchScript module, as one trained in Python would.
  void export_torchscript(const std::string& file, double dropout_p = -1,
                          bool carry_native = false) const;

  struct Impl;

 private:
  explicit NeuralModels(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace mpcmpnet
