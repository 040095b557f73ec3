#pragma once
// Private to src/nn: the generator's and discriminator's forward pass without libtorch, used
// for planning. At the batch sizes the planners use (1–16 rows; MP-Path scores 5 samples per
// step) libtorch spends most of a call in per-op dispatch and OpenBLAS's small-M GEMM, 4–5×
// the arithmetic. Here each weight matrix is stored in 16-column panels and a register-blocked
// kernel streams it once per call for up to 6 rows at a time. Outputs equal libtorch's to float
// rounding; dropout draws the same masks from the same seed (rng_mask's order). For more than
// 16 rows Eigen's GEMM on a plain copy of the weights is faster.
#include <cstdint>
#include <string>
#include <vector>

#include "mpcmpnet/core/io.hpp"
#include "mpcmpnet/core/rng.hpp"
#include "mpcmpnet/core/weights.hpp"

namespace mpcmpnet::nnimpl {

// Dropout factors (0 or 1/(1−p)) for `count` elements: 16 random bits per element, four
// elements per draw of `rng`, in order. Planning's dropout (G's randomness) uses these masks on
// both inference paths, so a seed gives the same masks on either. `draws`: scratch.
void dropout_mask(Rng& rng, std::size_t count, double p, float* out,
                  std::vector<std::uint64_t>& draws);

// Rescales rows[r·ld + offset … + 3] (a quaternion) to unit norm (norm clamped at 1e-6, as
// the libtorch networks do).
void normalize_quaternions(float* rows, int n, int ld, int offset);

// A multi-hypothesis generator (architecture `generator.heads` K > 1) outputs per row K
// steps of nx values, then K logits: the heads keep the modes of the expert's next states
// apart where one mean would land between them. `generator_heads` reads K (1 when absent) and
// throws std::invalid_argument outside [1, 16]; `generator_outputs` is the row width. The
// controller's heads (rows of control_dim + 1 values) are laid out the same way.
int generator_heads(const Json& generator, const char* part = "generator");
inline int generator_outputs(int nx, int heads) {
  return heads == 1 ? nx : heads * (nx + 1);
}
// Whether G's quaternion is renormalised after its MLP (after the step is added, or a head is
// picked) rather than by the MLP's last layer.
inline bool quaternion_after_mlp(bool predict_delta, int heads) {
  return predict_delta || heads > 1;
}
// The head a row takes: drawn from softmax(logits) with one uniform draw of `rng`, or the most
// probable one (rng null). Both inference paths draw after the row's dropout masks.
int pick_head(const float* logits, int heads, Rng* rng);
// Rows of generator_outputs(nx, heads) values → the picked heads' nx values, packed in place.
void select_heads(float* rows, int n, int nx, int heads, Rng* rng);

// One Linear(in, out) restricted to some of its input columns: y = x · W[:, cols]ᵀ (+ b).
class DenseLayer {
 public:
  static constexpr int kPanel = 16;  // columns per weight panel (two AVX2 registers)
  DenseLayer() = default;
  // `weight`: out × weight_cols, row-major (torch's layout); `inputs`: the columns of it that
  // this layer reads, in order; `bias`: out values or null.
  DenseLayer(const float* weight, int weight_cols, const std::vector<int>& inputs,
             const float* bias, int out);
  int in() const { return in_; }
  int out() const { return out_; }
  int padded_out() const { return padded_; }  // y's row width: out rounded up to kPanel
  // y (n × padded_out, row stride ldy) = x (n × in, row stride ldx) · Wᵀ + b; with
  // `bias_row`, a per-call row (padded_out values) is added instead of the bias.
  void apply(const float* x, int ldx, int n, float* y, int ldy,
             const float* bias_row = nullptr) const;

 private:
  int in_ = 0, out_ = 0, padded_ = 0;
  std::vector<float> panels_;  // panel q: in × kPanel floats, columns 16q … 16q+15
  std::vector<float> plain_;   // in × padded_out row-major (Eigen, n > 16)
  std::vector<float> bias_;    // padded_out (zeros past out, and when there is no bias)
};

// The MLP of networks.hpp ("mlp" or "residual"; PReLU with one slope or leaky ReLU 0.01;
// dropout on some layers; a final Linear; optional quaternion normalisation of the output).
// The input row is [prefix | x | suffix]: the planners vary only x (the state) within a call,
// so the first layer's prefix/suffix part (world encoding, goal) is computed once per call.
class InferenceMlp {
 public:
  struct Block {
    DenseLayer l1_var, l1_const;      // first Linear of the block (block 0: split by input)
    DenseLayer l2;                    // residual: second Linear
    DenseLayer skip_var, skip_const;  // residual: bias-free projection of the skip (if any)
    bool identity_skip = false;       // residual with in == out: skip = the input itself
    float slope1 = 0.01f, slope2 = 0.01f;
    bool dropout = false;
  };
  struct Scratch {
    std::vector<float> a, b, c, row, mask;
    std::vector<std::uint64_t> draws;
  };

  InferenceMlp() = default;
  InferenceMlp(std::vector<Block> blocks, DenseLayer out, bool residual, double dropout_p,
               int quat_offset, int prefix, int var, int suffix);
  // y (n × out_dim) for rows x (n × var_dim) and the constant parts (prefix_dim + suffix_dim
  // values, prefix first). rng non-null: dropout masks from it, as nnimpl::rng_mask draws them.
  void forward(const float* x, int n, const float* constant, Rng* rng, float* y, Scratch& s) const;

 private:
  std::vector<Block> blocks_;
  DenseLayer out_;
  bool residual_ = false;
  double p_ = 0;
  int quat_ = -1, prefix_ = 0, var_ = 0, suffix_ = 0;
  int max_padded_ = 0;  // widest layer output, padded
};

// The MLP described by `cfg` (an architecture part: type, activation, hidden, dropout,
// dropout_layers) with the parameters `prefix` + "l0.weight" … "out.bias" of `w`, the names
// libtorch's modules give them (src/nn/torch/networks.hpp). Input [prefix | var | suffix].
// Throws Error naming `where` for a missing parameter or a shape that does not fit.
InferenceMlp build_mlp(const Json& cfg, const Weights& w, const std::string& prefix, int prefix_dim,
                       int var, int suffix, int out, int quat_offset, const std::string& where);

// The world encoder: per conv layer Conv2d(k, stride) → PReLU → MaxPool(2), then flatten
// (channel-major) and Linear → PReLU … → Linear. Runs once per world.
class InferenceEncoder {
 public:
  InferenceEncoder() = default;
  // `cfg`: the architecture's encoder part; parameters prefix + "conv0.weight" … "fcN.bias".
  InferenceEncoder(const Json& cfg, const Weights& w, const std::string& prefix, int channels,
                   int height, int width, const std::string& where);
  int out_dim() const { return out_dim_; }
  // `chw`: channels × height × width values → out_dim values.
  std::vector<float> encode(const std::vector<float>& chw) const;

 private:
  struct Conv {
    int in = 0, out = 0, k = 0, stride = 1, h = 0, w = 0;  // h, w: the layer's input size
    std::vector<float> weight, bias;                       // out × (in·k·k), out
    float slope = 0.25f;
  };
  struct Fc {
    std::vector<float> weight, bias;  // out × in, out
    int in = 0, out = 0;
    float slope = 0.25f;
  };
  std::vector<Conv> convs_;
  std::vector<Fc> fcs_;
  int out_dim_ = 0;
};

}  // namespace mpcmpnet::nnimpl
