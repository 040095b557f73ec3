#pragma once
// Private to src/nn: what a NeuralModels holds. The torch-free side (src/nn/models.cpp) plans
// with the networks rebuilt from their named weights (inference.hpp); libtorch's side
// (src/nn/torch/) adds the trainable networks and TorchScript modules through TorchHooks, which
// a program gets by linking mpcmpnet::torch.
#include <memory>
#include <string>
#include <vector>

#include "inference.hpp"
#include "mpcmpnet/core/weights.hpp"
#include "mpcmpnet/nn/models.hpp"

namespace mpcmpnet::nnimpl {

// What the networks need to know about a system.
struct SystemInfo {
  std::string name;
  int nx = 0;
  std::vector<double> scale;
  std::vector<bool> angle;
  int quat = -1;  // quaternion offset (S::kQuatOffset) or −1
  std::vector<std::size_t> voxel_shape;
  int channels = 1, height = 32, width = 32;
  std::size_t cells = 0;
  // The controller's outputs: controls within [u_lo, u_hi] and a hold time up to
  // max_steps · dt (S's longest SST edge).
  int nu = 0;
  std::vector<double> u_lo, u_hi;
  double dt = 0;
  int max_steps = 1;
};
SystemInfo system_info(const std::string& system);
// The controller's rows: (control, hold time in s) ↔ network values in [−1, 1] (the control box
// and [0, max_steps · dt] mapped linearly); back, values are clamped to [−1, 1] and the hold
// time rounds to whole steps in [1, max_steps].
void normalize_controls(const SystemInfo& s, const double* in, int n, float* out);
void denormalize_controls(const SystemInfo& s, const float* in, int n, double* u, int* steps);
// Voxels (world/voxel.hpp layout) → [C, H, W]: 2-D [ix][iy] → [1][ix][iy]; 3-D [ix][iy][iz] →
// [iz][ix][iy] (the z slices are the channels).
std::vector<float> voxels_to_chw(const SystemInfo& s, const std::vector<float>& voxels);
// Normalised float rows from real states (quaternion sign canonical), and back (projected).
void normalize_rows(const SystemInfo& s, const double* in, int n, float* out);
void denormalize_rows(const SystemInfo& s, const float* in, int n, double* out);
// model.json fields common to every model (format, system, dims, normalisation, architecture).
Json model_metadata(const SystemInfo& s, const Json& arch);

// libtorch's computation of a model: a TorchScript module, or the trainable networks (which
// compute what the torch-free networks do, to float rounding). Rows are normalised.
class TorchPart {
 public:
  virtual ~TorchPart() = default;
  virtual bool jit() const = 0;
  virtual void set_world(const std::vector<float>& voxels) = 0;
  // G's next states (n × nx); `seed` null: dropout off (the mean prediction).
  virtual void generate(const float* x, int n, const float* goal, const std::uint64_t* seed,
                        std::vector<float>& out) = 0;
  // D's time-to-go in seconds (time_scale applied).
  virtual void score(const float* x, int n, const float* goal, std::vector<float>& out) = 0;
};

struct TorchHooks {
  // A TorchScript file or a folder whose weights are libtorch's (weights.pt).
  std::unique_ptr<NeuralModels::Impl> (*load)(const std::string& path,
                                              const std::string& system) = nullptr;
  // The trainable networks of a torch-free model (arch + weights).
  std::unique_ptr<TorchPart> (*make_part)(const NeuralModels::Impl& impl) = nullptr;
};
TorchHooks& torch_hooks();

}  // namespace mpcmpnet::nnimpl

namespace mpcmpnet {

struct NeuralModels::Impl {
  nnimpl::SystemInfo sys;
  Json meta, arch;
  double time_scale = 1.0;
  std::string source;
  bool has_world = false;
  // The named parameters (empty for TorchScript modules).
  Weights weights;
  // The torch-free networks (when the weights and architecture allow them), and whether the
  // planners' calls use them.
  bool runtime_available = false, use_runtime = false;
  nnimpl::InferenceEncoder enc_g, enc_d;
  nnimpl::InferenceMlp gen, disc;
  // The controller C (architecture part "controller"; absent in models without one).
  bool has_controller = false;
  nnimpl::InferenceEncoder enc_c;
  nnimpl::InferenceMlp ctrl, ctrl_rows;  // ctrl_rows: a goal per row (input [x | goal])
  int controller_heads = 1;
  bool predict_delta = false;
  int heads = 1;  // generator hypotheses (inference.hpp, generator_heads)
  std::unique_ptr<nnimpl::TorchPart> torch;

  std::vector<float> voxels;  // the world's grid (a libtorch part made later encodes it too)
  std::vector<float> zg, zd, zc, xs, constant, ys;
  nnimpl::InferenceMlp::Scratch scratch;

  // Builds the torch-free networks from arch + weights; throws Error naming `where`.
  void build_runtime(const std::string& where);
};

}  // namespace mpcmpnet
