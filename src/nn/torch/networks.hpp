#pragma once
// Private to src/nn: the libtorch modules (docs/NETWORKS.md). Architectures come from JSON
// (default_architecture: each system's kNetworkArchitecture on a shared discriminator); every
// module can also emit TorchScript source for the same computation (export to a torch::jit module
// made in C++).
#include <torch/torch.h>

#include <string>
#include <vector>

#include "../model_impl.hpp"
#include "mpcmpnet/core/io.hpp"
#include "mpcmpnet/core/rng.hpp"

namespace mpcmpnet::nnimpl {

enum class DropMode { kOff, kTorch, kMask };

// Dropout mask (values 0 or 1/(1−p)) from our own xoshiro stream (dropout_mask, inference.hpp;
// torch's Bernoulli is ~⅔ of the inference cost at batch 1).
inline torch::Tensor rng_mask(Rng& rng, std::int64_t rows, std::int64_t cols, double p) {
  torch::Tensor m = torch::empty({rows, cols}, torch::kFloat32);
  std::vector<std::uint64_t> draws;
  dropout_mask(rng, static_cast<std::size_t>(rows * cols), p, m.data_ptr<float>(), draws);
  return m;
}

inline std::string ts_name(const std::string& dotted) {
  std::string s = dotted;
  for (char& c : s)
    if (c == '.') c = '_';
  return s;
}

// Conv(k, s) → PReLU → MaxPool2 per conv layer, flatten, Linear → PReLU … → Linear.
class EncoderImpl : public torch::nn::Module {
 public:
  EncoderImpl(const Json& cfg, int in_channels, int height, int width) {
    int c = in_channels, h = height, w = width;
    int i = 0;
    for (const Json& l : cfg.at("convs")) {
      const int out = l.at("out").get<int>(), k = l.at("kernel").get<int>(),
                s = l.value("stride", 1);
      convs_.push_back(
          register_module("conv" + std::to_string(i),
                          torch::nn::Conv2d(torch::nn::Conv2dOptions(c, out, k).stride(s))));
      cacts_.push_back(register_module("cact" + std::to_string(i), torch::nn::PReLU()));
      strides_.push_back(s);
      h = (h - k) / s + 1;
      w = (w - k) / s + 1;
      h /= 2;
      w /= 2;
      if (h < 1 || w < 1) throw std::invalid_argument("encoder layers shrink the grid to nothing");
      c = out;
      ++i;
    }
    int in = c * h * w;
    const auto& fc = cfg.at("fc");
    if (fc.empty()) throw std::invalid_argument("encoder needs at least one fc layer");
    for (std::size_t j = 0; j < fc.size(); ++j) {
      const int out = fc[j].get<int>();
      fcs_.push_back(register_module("fc" + std::to_string(j), torch::nn::Linear(in, out)));
      if (j + 1 < fc.size())
        facts_.push_back(register_module("fact" + std::to_string(j), torch::nn::PReLU()));
      in = out;
    }
    out_dim = in;
  }
  torch::Tensor forward(torch::Tensor x) {
    for (std::size_t i = 0; i < convs_.size(); ++i)
      x = torch::max_pool2d(cacts_[i]->forward(convs_[i]->forward(x)), 2);
    x = x.reshape({x.size(0), -1});
    for (std::size_t j = 0; j < fcs_.size(); ++j) {
      x = fcs_[j]->forward(x);
      if (j + 1 < fcs_.size()) x = facts_[j]->forward(x);
    }
    return x;
  }
  // TorchScript lines computing `out` from `in`; parameter names are prefix + dotted → '_'.
  std::string torchscript(const std::string& p, const std::string& in,
                          const std::string& out) const {
    std::string s = "    " + out + " = " + in + "\n";
    for (std::size_t i = 0; i < convs_.size(); ++i) {
      const std::string c = p + "conv" + std::to_string(i) + "_",
                        a = p + "cact" + std::to_string(i) + "_weight";
      s += "    " + out + " = torch.max_pool2d(torch.prelu(torch.conv2d(" + out + ", self." + c +
           "weight, self." + c + "bias, [" + std::to_string(strides_[i]) + ", " +
           std::to_string(strides_[i]) + "]), self." + a + "), [2, 2])\n";
    }
    s += "    " + out + " = " + out + ".reshape([" + out + ".size(0), -1])\n";
    for (std::size_t j = 0; j < fcs_.size(); ++j) {
      const std::string f = p + "fc" + std::to_string(j) + "_";
      s +=
          "    " + out + " = torch.linear(" + out + ", self." + f + "weight, self." + f + "bias)\n";
      if (j + 1 < fcs_.size())
        s += "    " + out + " = torch.prelu(" + out + ", self." + p + "fact" + std::to_string(j) +
             "_weight)\n";
    }
    return s;
  }
  int out_dim = 0;

 private:
  std::vector<torch::nn::Conv2d> convs_;
  std::vector<torch::nn::PReLU> cacts_;
  std::vector<int> strides_;
  std::vector<torch::nn::Linear> fcs_;
  std::vector<torch::nn::PReLU> facts_;
};
TORCH_MODULE(Encoder);

// MLP ("mlp": Linear → act [→ dropout]) or residual MLP ("residual": per block
// a = act(L1 x); h = act(L2 a + skip(x)) [→ dropout], skip = x or a bias-free projection),
// then a final Linear. quat_offset ≥ 0: output[q..q+3] normalised (a quaternion, S::kQuatOffset).
class MlpImpl : public torch::nn::Module {
 public:
  MlpImpl(const Json& cfg, int in, int out, int quat_offset) : quat_offset_(quat_offset) {
    residual_ = cfg.value("type", std::string("mlp")) == "residual";
    const std::string act = cfg.value("activation", std::string("prelu"));
    if (act != "prelu" && act != "leaky_relu")
      throw std::invalid_argument("activation must be prelu or leaky_relu");
    if (cfg.value("type", std::string("mlp")) != "mlp" && !residual_)
      throw std::invalid_argument("type must be mlp or residual");
    prelu_ = act == "prelu";
    p_ = cfg.value("dropout", 0.0);
    if (p_ < 0 || p_ >= 1) throw std::invalid_argument("dropout must be in [0, 1)");
    const auto& hidden = cfg.at("hidden");
    std::vector<int> dl;
    if (cfg.contains("dropout_layers")) dl = cfg.at("dropout_layers").get<std::vector<int>>();
    int d = in;
    for (std::size_t i = 0; i < hidden.size(); ++i) {
      const int h = hidden[i].get<int>();
      const std::string n = std::to_string(i);
      l1_.push_back(register_module("l" + n, torch::nn::Linear(d, h)));
      if (prelu_) a1_.push_back(register_module("a" + n, torch::nn::PReLU()));
      if (residual_) {
        l2_.push_back(register_module("m" + n, torch::nn::Linear(h, h)));
        if (prelu_) a2_.push_back(register_module("b" + n, torch::nn::PReLU()));
        proj_.push_back(
            d != h ? register_module("s" + n,
                                     torch::nn::Linear(torch::nn::LinearOptions(d, h).bias(false)))
                   : torch::nn::Linear(nullptr));
      }
      drop_.push_back(p_ > 0 && std::find(dl.begin(), dl.end(), static_cast<int>(i)) != dl.end());
      d = h;
    }
    out_ = register_module("out", torch::nn::Linear(d, out));
  }

  torch::Tensor forward(torch::Tensor x, DropMode mode = DropMode::kOff, Rng* rng = nullptr) {
    for (std::size_t i = 0; i < l1_.size(); ++i) {
      torch::Tensor h = act(l1_[i]->forward(x), i, 0);
      if (residual_) {
        torch::Tensor skip = proj_[i] ? proj_[i]->forward(x) : x;
        h = act(l2_[i]->forward(h) + skip, i, 1);
      }
      if (drop_[i] && mode != DropMode::kOff) {
        if (mode == DropMode::kMask)
          h = h * rng_mask(*rng, h.size(0), h.size(1), p_);
        else
          h = torch::dropout(h, p_, true);
      }
      x = h;
    }
    x = out_->forward(x);
    if (quat_offset_ >= 0) {
      torch::Tensor q = x.slice(1, quat_offset_, quat_offset_ + 4);
      q = q / q.norm(2, 1, true).clamp_min(1e-6);
      x = torch::cat({x.slice(1, 0, quat_offset_), q, x.slice(1, quat_offset_ + 4)}, 1);
    }
    return x;
  }

  std::string torchscript(const std::string& p, const std::string& in, const std::string& out,
                          double dropout_p) const {
    std::string s = "    " + out + " = " + in + "\n";
    auto lin = [&](const std::string& name, const std::string& v, bool bias) {
      return "torch.linear(" + v + ", self." + p + name + "_weight, " +
             (bias ? "self." + p + name + "_bias" : "None") + ")";
    };
    auto actf = [&](const std::string& v, const std::string& name) {
      return prelu_ ? "torch.prelu(" + v + ", self." + p + name + "_weight)"
                    : "torch.leaky_relu(" + v + ", 0.01)";
    };
    for (std::size_t i = 0; i < l1_.size(); ++i) {
      const std::string n = std::to_string(i);
      s += "    h = " + actf(lin("l" + n, out, true), "a" + n) + "\n";
      if (residual_) {
        const std::string skip = proj_[i] ? lin("s" + n, out, false) : out;
        s += "    h = " + actf(lin("m" + n, "h", true) + " + " + skip, "b" + n) + "\n";
      }
      if (drop_[i] && dropout_p > 0)
        s += "    h = torch.dropout(h, " + std::to_string(dropout_p) + ", True)\n";
      s += "    " + out + " = h\n";
    }
    s += "    " + out + " = " + lin("out", out, true) + "\n";
    if (quat_offset_ >= 0) {
      const std::string a = std::to_string(quat_offset_), b = std::to_string(quat_offset_ + 4);
      s += "    q = " + out + "[:, " + a + ":" + b + "]\n";
      s += "    q = q / torch.clamp_min(torch.norm(q, 2, 1, True), 1e-6)\n";
      s += "    " + out + " = torch.cat([" + out + "[:, 0:" + a + "], q, " + out + "[:, " + b +
           ":]], 1)\n";
    }
    return s;
  }
  double dropout_p() const { return p_; }

  bool has_hidden_layers() const { return !l1_.empty(); }

 private:
  torch::Tensor act(const torch::Tensor& v, std::size_t i, int which) {
    if (!prelu_) return torch::leaky_relu(v, 0.01);
    return which == 0 ? a1_[i]->forward(v) : a2_[i]->forward(v);
  }
  bool residual_ = false, prelu_ = true;
  double p_ = 0;
  int quat_offset_ = -1;
  std::vector<torch::nn::Linear> l1_, l2_, proj_;
  std::vector<torch::nn::PReLU> a1_, a2_;
  std::vector<bool> drop_;
  torch::nn::Linear out_{nullptr};
};
TORCH_MODULE(Mlp);

// The four networks of one model. Shapes: voxels [B, C, H, W]; states normalised [B, nx].
class NetImpl : public torch::nn::Module {
 public:
  NetImpl(const Json& arch, int nx, int channels, int height, int width, int quat_offset, int nu) {
    enc_g = register_module("enc_g", Encoder(arch.at("encoder"), channels, height, width));
    const Json& de = arch.contains("discriminator_encoder") ? arch.at("discriminator_encoder")
                                                            : arch.at("encoder");
    enc_d = register_module("enc_d", Encoder(de, channels, height, width));
    // predict_delta: G outputs the step x_next − x (normalised) and the network adds x; the
    // quaternion is renormalised after the addition. Next waypoints lie close to the current
    // state, so learning the step is far easier than learning the absolute state.
    predict_delta = arch.at("generator").value("predict_delta", false);
    quat = quat_offset;
    this->nx = nx;
    heads = generator_heads(arch.at("generator"));
    // Several heads: K steps, then K logits (inference.hpp).
    gen = register_module(
        "gen", Mlp(arch.at("generator"), enc_g->out_dim + 2 * nx, generator_outputs(nx, heads),
                   quaternion_after_mlp(predict_delta, heads) ? -1 : quat_offset));
    disc = register_module("disc", Mlp(arch.at("discriminator"), enc_d->out_dim + 2 * nx, 1, -1));
    // The controller C: its own encoder (the encoder's architecture) and an MLP whose rows are
    // normalised (control, hold time), with heads as G's.
    if (arch.contains("controller")) {
      nc = nu + 1;
      controller_heads = generator_heads(arch.at("controller"), "controller");
      enc_c = register_module("enc_c", Encoder(arch.at("encoder"), channels, height, width));
      ctrl = register_module("ctrl", Mlp(arch.at("controller"), enc_c->out_dim + 2 * nx,
                                         generator_outputs(nc, controller_heads), -1));
    }
  }
  bool has_controller() const { return nc > 0; }
  // C's normalised (control, hold time) rows [B, nu + 1], a head per row as generate() picks.
  torch::Tensor controls(const torch::Tensor& z, const torch::Tensor& x, const torch::Tensor& g,
                         DropMode mode = DropMode::kOff, Rng* rng = nullptr) {
    torch::Tensor y = ctrl->forward(torch::cat({z, x, g}, 1), mode, rng);
    return controller_heads > 1 ? pick_rows(y, controller_heads, nc, mode, rng) : y;
  }
  // Every head's rows [B, K, nu + 1] and the logits [B, K] (training, heads > 1).
  std::pair<torch::Tensor, torch::Tensor> control_heads(const torch::Tensor& z,
                                                        const torch::Tensor& x,
                                                        const torch::Tensor& g, DropMode mode) {
    torch::Tensor y = ctrl->forward(torch::cat({z, x, g}, 1), mode, nullptr);
    const std::int64_t k = controller_heads;
    return {y.slice(1, 0, k * nc).reshape({y.size(0), k, nc}), y.slice(1, k * nc)};
  }
  // G's next states [B, nx]. Several heads: each row's head drawn with `rng` (kMask, after
  // the dropout masks, as the torch-free path draws it), else the most probable one.
  torch::Tensor generate(const torch::Tensor& z, const torch::Tensor& x, const torch::Tensor& g,
                         DropMode mode = DropMode::kOff, Rng* rng = nullptr) {
    torch::Tensor y = gen->forward(torch::cat({z, x, g}, 1), mode, rng);
    if (heads > 1) y = pick_rows(y, heads, nx, mode, rng);
    return finish(y, x);
  }
  // Every head's next state [B, K, nx] and the logits [B, K] (training, heads > 1).
  std::pair<torch::Tensor, torch::Tensor> generate_heads(const torch::Tensor& z,
                                                         const torch::Tensor& x,
                                                         const torch::Tensor& g, DropMode mode) {
    torch::Tensor y = gen->forward(torch::cat({z, x, g}, 1), mode, nullptr);
    const std::int64_t b = y.size(0);
    torch::Tensor h = y.slice(1, 0, heads * nx).reshape({b * heads, nx});
    h = finish(h, x.unsqueeze(1).expand({b, heads, nx}).reshape({b * heads, nx}));
    return {h.reshape({b, heads, nx}), y.slice(1, heads * nx)};
  }
  // Scaled time-to-go (× time_scale = seconds), shape [B].
  torch::Tensor score(const torch::Tensor& z, const torch::Tensor& x, const torch::Tensor& g) {
    return disc->forward(torch::cat({z, x, g}, 1)).squeeze(1);
  }
  Encoder enc_g{nullptr}, enc_d{nullptr}, enc_c{nullptr};
  Mlp gen{nullptr}, disc{nullptr}, ctrl{nullptr};
  bool predict_delta = false;
  int quat = -1, nx = 0, heads = 1;
  int nc = 0, controller_heads = 1;  // C's row width (0: no controller) and heads

 private:
  // Rows of K heads of `width` values then K logits → each row's head (drawn with `rng` under
  // kMask, after the dropout masks, as the torch-free path draws it; else the most probable).
  static torch::Tensor pick_rows(const torch::Tensor& y, int k, int width, DropMode mode,
                                 Rng* rng) {
    const torch::Tensor logits = y.slice(1, k * width).contiguous();
    std::vector<std::int64_t> pick(static_cast<std::size_t>(y.size(0)));
    const float* l = logits.data_ptr<float>();
    for (std::size_t r = 0; r < pick.size(); ++r)
      pick[r] = pick_head(l + r * static_cast<std::size_t>(k), k,
                          mode == DropMode::kMask ? rng : nullptr);
    const torch::Tensor idx =
        torch::tensor(pick, torch::kInt64).view({-1, 1, 1}).expand({-1, 1, width});
    return y.slice(1, 0, k * width).reshape({-1, k, width}).gather(1, idx).squeeze(1);
  }
  // The step added to x (predict_delta) and the quaternion renormalised where the Mlp did not.
  torch::Tensor finish(torch::Tensor y, const torch::Tensor& x) const {
    if (predict_delta) y = y + x;
    if (quat >= 0 && quaternion_after_mlp(predict_delta, heads)) {
      torch::Tensor q = y.slice(1, quat, quat + 4);
      q = q / q.norm(2, 1, true).clamp_min(1e-6);
      y = torch::cat({y.slice(1, 0, quat), q, y.slice(1, quat + 4)}, 1);
    }
    return y;
  }
};
TORCH_MODULE(Net);

}  // namespace mpcmpnet::nnimpl

namespace mpcmpnet::nnimpl {

// Voxels (world/voxel.hpp layout) → [C, H, W] (voxels_to_chw).
torch::Tensor voxels_to_tensor(const SystemInfo& s, const std::vector<float>& voxels);
Net make_net(const SystemInfo& s, const Json& arch);
// Copies parameters whose names start with one of `prefixes` from `src` into `dst`.
void copy_parameters(Net& dst, const Net& src, const std::vector<std::string>& prefixes);
// The named parameters as plain arrays (core/weights.hpp), and back (every parameter must be
// there with its shape and finite; errors name `where`).
Weights net_weights(const Net& net);
void set_net_weights(Net& net, const Weights& w, const std::string& where);
// Saves `net` atomically as a safetensors file / loads it (a safetensors file, or libtorch's
// own format for weights.pt), checking every parameter's shape against a fresh network of the
// same architecture; errors name the file.
void save_net_atomic(const Net& net, const std::string& path);
void load_net_checked(Net& net, const std::string& path);

}  // namespace mpcmpnet::nnimpl
