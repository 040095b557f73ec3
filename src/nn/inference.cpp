// libtorch-free MLP inference (inference.hpp). Compiled with -ffp-contract=fast (CMakeLists):
// the multiply-adds become FMAs; nothing here has to match other translation units bit for bit.
#include "inference.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "mpcmpnet/core/error.hpp"

namespace mpcmpnet::nnimpl {

namespace {

using f32x8 = float __attribute__((vector_size(32)));
inline f32x8 load8(const float* p) {
  f32x8 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store8(float* p, f32x8 v) {
  std::memcpy(p, &v, sizeof v);
}

constexpr int kPanel = DenseLayer::kPanel;

// R rows × P panels: 2·R·P accumulators stay in registers while the P weight panels stream
// once, front to back (contiguous, so the hardware prefetcher follows).
template <int R, int P>
inline void panel_block(const float* x, int ldx, int in, const float* panels, const float* b,
                        float* y, int ldy, int q0) {
  f32x8 acc[R][2 * P];
  for (int p = 0; p < P; ++p)
    for (int h = 0; h < 2; ++h) {
      const f32x8 bias = load8(b + (q0 + p) * kPanel + 8 * h);
      for (int r = 0; r < R; ++r) acc[r][2 * p + h] = bias;
    }
  const float* w[P];
  for (int p = 0; p < P; ++p) w[p] = panels + static_cast<std::size_t>(q0 + p) * in * kPanel;
  for (int i = 0; i < in; ++i) {
    f32x8 wv[2 * P];
    for (int p = 0; p < P; ++p) {
      wv[2 * p] = load8(w[p] + i * kPanel);
      wv[2 * p + 1] = load8(w[p] + i * kPanel + 8);
    }
    for (int r = 0; r < R; ++r) {
      const float s = x[r * ldx + i];
      for (int k = 0; k < 2 * P; ++k) acc[r][k] += s * wv[k];
    }
  }
  for (int r = 0; r < R; ++r)
    for (int p = 0; p < P; ++p) {
      store8(y + r * ldy + (q0 + p) * kPanel, acc[r][2 * p]);
      store8(y + r * ldy + (q0 + p) * kPanel + 8, acc[r][2 * p + 1]);
    }
}

// Fewer rows, more panels at once: enough independent accumulators to hide the FMA latency.
template <int R>
void row_block(const float* x, int ldx, int in, const float* panels, const float* b, float* y,
               int ldy, int q_begin, int q_end) {
  constexpr int P = R == 1 ? 4 : R == 2 ? 2 : 1;
  int q = q_begin;
  for (; q + P <= q_end; q += P) panel_block<R, P>(x, ldx, in, panels, b, y, ldy, q);
  if constexpr (P > 1)
    for (; q < q_end; ++q) panel_block<R, 1>(x, ldx, in, panels, b, y, ldy, q);
}

void rows(int r, const float* x, int ldx, int in, const float* panels, const float* b, float* y,
          int ldy, int q0, int q1) {
  switch (r) {
    case 1:
      return row_block<1>(x, ldx, in, panels, b, y, ldy, q0, q1);
    case 2:
      return row_block<2>(x, ldx, in, panels, b, y, ldy, q0, q1);
    case 3:
      return row_block<3>(x, ldx, in, panels, b, y, ldy, q0, q1);
    case 4:
      return row_block<4>(x, ldx, in, panels, b, y, ldy, q0, q1);
    case 5:
      return row_block<5>(x, ldx, in, panels, b, y, ldy, q0, q1);
    default:
      return row_block<6>(x, ldx, in, panels, b, y, ldy, q0, q1);
  }
}

inline void activate(float* y, int n, int ld, float slope) {
  for (int r = 0; r < n; ++r) {
    float* v = y + static_cast<std::size_t>(r) * ld;
    for (int c = 0; c < ld; ++c) v[c] = v[c] > 0.0f ? v[c] : slope * v[c];
  }
}

void apply_dropout(float* y, int n, int width, int ld, double p, Rng& rng,
                   std::vector<std::uint64_t>& draws, std::vector<float>& mask) {
  const std::size_t total = static_cast<std::size_t>(n) * width;
  mask.resize(total);
  dropout_mask(rng, total, p, mask.data(), draws);
  for (int r = 0; r < n; ++r) {
    float* v = y + static_cast<std::size_t>(r) * ld;
    const float* f = mask.data() + static_cast<std::size_t>(r) * width;
    for (int c = 0; c < width; ++c) v[c] *= f[c];
  }
}

void grow(std::vector<float>& v, std::size_t n) {
  if (v.size() < n) v.resize(n);
}

}  // namespace

int generator_heads(const Json& generator, const char* part) {
  if (!generator.contains("heads")) return 1;
  const Json& h = generator.at("heads");
  if (!h.is_number_integer() || h.get<int>() < 1 || h.get<int>() > 16)
    throw std::invalid_argument(std::string(part) + ".heads must be an integer in [1, 16]");
  return h.get<int>();
}

int pick_head(const float* logits, int heads, Rng* rng) {
  int best = 0;
  for (int k = 1; k < heads; ++k)
    if (logits[k] > logits[best]) best = k;
  if (!rng) return best;
  double w[16], total = 0;
  for (int k = 0; k < heads; ++k) total += w[k] = std::exp(double(logits[k] - logits[best]));
  double u = rng->uniform01() * total;
  for (int k = 0; k < heads; ++k) {
    u -= w[k];
    if (u < 0) return k;
  }
  return heads - 1;
}

void select_heads(float* rows, int n, int nx, int heads, Rng* rng) {
  if (heads == 1) return;
  const int width = generator_outputs(nx, heads);
  for (int r = 0; r < n; ++r) {
    const float* row = rows + static_cast<std::ptrdiff_t>(r) * width;
    const int k = pick_head(row + heads * nx, heads, rng);
    // Packed row r never reaches past the start of source row r (r·nx + nx ≤ r·width for
    // r ≥ 1); row 0 may move within itself.
    std::memmove(rows + static_cast<std::ptrdiff_t>(r) * nx, row + k * nx,
                 sizeof(float) * static_cast<std::size_t>(nx));
  }
}

// Branch-free and eight at a time: the keep/drop decision is random, so a branch per element
// mispredicts half the time (9× slower).
void dropout_mask(Rng& rng, std::size_t count, double p, float* out,
                  std::vector<std::uint64_t>& draws) {
  using i32x8 = std::int32_t __attribute__((vector_size(32)));
  using u16x8 = std::uint16_t __attribute__((vector_size(16)));
  const auto threshold = static_cast<std::int32_t>(p * 65536.0 + 0.5);
  const auto keep = static_cast<float>(1.0 / (1.0 - p));
  std::int32_t keep_bits;
  std::memcpy(&keep_bits, &keep, sizeof keep_bits);
  const std::size_t nd = (count + 3) / 4;
  draws.resize(nd);
  for (std::size_t k = 0; k < nd; ++k) draws[k] = rng.next();
  std::size_t k = 0;
  for (; 4 * k + 8 <= count; k += 2) {
    u16x8 bits;  // lane j = bits 16j … 16j+15 of draws[k], then of draws[k + 1]
    std::memcpy(&bits, &draws[k], sizeof bits);
    const i32x8 m =
        (__builtin_convertvector(bits, i32x8) >= threshold) & keep_bits;  // keep or 0.0f
    std::memcpy(out + 4 * k, &m, sizeof m);
  }
  for (std::size_t e = 4 * k; e < count; ++e) {
    const auto b = static_cast<std::int32_t>((draws[e / 4] >> (16 * (e % 4))) & 0xffffu);
    out[e] = b >= threshold ? keep : 0.0f;
  }
}

void normalize_quaternions(float* rows, int n, int ld, int offset) {
  for (int r = 0; r < n; ++r) {
    float* q = rows + static_cast<std::size_t>(r) * ld + offset;
    const float norm =
        std::max(std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]), 1e-6f);
    for (int k = 0; k < 4; ++k) q[k] /= norm;
  }
}

DenseLayer::DenseLayer(const float* weight, int weight_cols, const std::vector<int>& inputs,
                       const float* bias, int out)
    : in_(static_cast<int>(inputs.size())),
      out_(out),
      padded_((out + kPanel - 1) / kPanel * kPanel) {
  if (out <= 0) throw std::invalid_argument("DenseLayer: no outputs");
  panels_.assign(static_cast<std::size_t>(in_) * padded_, 0.0f);
  plain_.assign(static_cast<std::size_t>(in_) * padded_, 0.0f);
  bias_.assign(static_cast<std::size_t>(padded_), 0.0f);
  for (int o = 0; o < out; ++o) {
    for (int i = 0; i < in_; ++i) {
      const float w =
          weight[static_cast<std::size_t>(o) * weight_cols + inputs[static_cast<std::size_t>(i)]];
      panels_[(static_cast<std::size_t>(o / kPanel) * in_ + i) * kPanel + o % kPanel] = w;
      plain_[static_cast<std::size_t>(i) * padded_ + o] = w;
    }
    if (bias) bias_[static_cast<std::size_t>(o)] = bias[o];
  }
}

void DenseLayer::apply(const float* x, int ldx, int n, float* y, int ldy,
                       const float* bias_row) const {
  const float* b = bias_row ? bias_row : bias_.data();
  if (n > 16) {
    using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    Eigen::Map<const RowMajor, 0, Eigen::OuterStride<>> X(x, n, in_, Eigen::OuterStride<>(ldx));
    Eigen::Map<const RowMajor> W(plain_.data(), in_, padded_);
    Eigen::Map<RowMajor, 0, Eigen::OuterStride<>> Y(y, n, padded_, Eigen::OuterStride<>(ldy));
    Eigen::Map<const Eigen::RowVectorXf> B(b, padded_);
    Y.noalias() = X * W;
    Y.rowwise() += B;
    return;
  }
  const int npanels = padded_ / kPanel;
  // Panels outermost (four at a time) so that each weight panel is reused by every row block.
  for (int q = 0; q < npanels; q += 4) {
    const int q1 = std::min(npanels, q + 4);
    for (int r = 0; r < n; r += 6)
      rows(std::min(6, n - r), x + static_cast<std::size_t>(r) * ldx, ldx, in_, panels_.data(), b,
           y + static_cast<std::size_t>(r) * ldy, ldy, q, q1);
  }
}

InferenceMlp::InferenceMlp(std::vector<Block> blocks, DenseLayer out, bool residual,
                           double dropout_p, int quat_offset, int prefix, int var, int suffix)
    : blocks_(std::move(blocks)),
      out_(std::move(out)),
      residual_(residual),
      p_(dropout_p),
      quat_(quat_offset),
      prefix_(prefix),
      var_(var),
      suffix_(suffix) {
  if (blocks_.empty()) throw std::invalid_argument("InferenceMlp: needs at least one hidden layer");
  max_padded_ = out_.padded_out();
  for (const Block& b : blocks_) max_padded_ = std::max(max_padded_, b.l1_var.padded_out());
}

void InferenceMlp::forward(const float* x, int n, const float* constant, Rng* rng, float* y,
                           Scratch& s) const {
  // Sized once per call, before any pointer into them is taken.
  const std::size_t rows = static_cast<std::size_t>(n) * max_padded_;
  grow(s.a, rows);
  grow(s.b, rows);
  grow(s.c, rows);
  grow(s.row, static_cast<std::size_t>(2) * max_padded_);
  const float* cur = x;  // the block's input: x, then s.a or s.b
  int ld = var_, width = var_;
  for (std::size_t bi = 0; bi < blocks_.size(); ++bi) {
    const Block& B = blocks_[bi];
    const int P = B.l1_var.padded_out();
    float* h = cur == s.a.data() ? s.b.data() : s.a.data();
    float* other = h == s.a.data() ? s.b.data() : s.a.data();  // cur's buffer (or free, block 0)
    if (bi == 0) {
      B.l1_const.apply(constant, 0, 1, s.row.data(), P);  // bias + W_const · (prefix, suffix)
      B.l1_var.apply(cur, ld, n, h, P, s.row.data());
    } else {
      B.l1_var.apply(cur, ld, n, h, P);
    }
    activate(h, n, P, B.slope1);
    if (residual_) {
      float* skip = s.c.data();
      if (B.identity_skip) {  // skip = the block's input; block 0's is [prefix | x | suffix]
        for (int r = 0; r < n; ++r) {
          const float* in = cur + static_cast<std::size_t>(r) * ld;
          float* o = skip + static_cast<std::size_t>(r) * P;
          std::fill(o, o + P, 0.0f);
          if (bi == 0) {
            std::copy(constant, constant + prefix_, o);
            std::copy(in, in + var_, o + prefix_);
            std::copy(constant + prefix_, constant + prefix_ + suffix_, o + prefix_ + var_);
          } else {
            std::copy(in, in + width, o);
          }
        }
      } else if (bi == 0) {
        B.skip_const.apply(constant, 0, 1, s.row.data() + P, P);
        B.skip_var.apply(cur, ld, n, skip, P, s.row.data() + P);
      } else {
        B.skip_var.apply(cur, ld, n, skip, P);
      }
      // The block's input is no longer needed: its buffer takes the second Linear's output.
      B.l2.apply(h, P, n, other, P);
      for (std::size_t k = 0; k < static_cast<std::size_t>(n) * P; ++k) other[k] += skip[k];
      activate(other, n, P, B.slope2);
      h = other;
    }
    if (B.dropout && rng) apply_dropout(h, n, B.l1_var.out(), P, p_, *rng, s.draws, s.mask);
    cur = h;
    ld = P;
    width = B.l1_var.out();
  }
  const int PO = out_.padded_out(), no = out_.out();
  float* o = cur == s.a.data() ? s.b.data() : s.a.data();
  out_.apply(cur, ld, n, o, PO);
  for (int r = 0; r < n; ++r)
    std::copy(o + static_cast<std::size_t>(r) * PO, o + static_cast<std::size_t>(r) * PO + no,
              y + static_cast<std::size_t>(r) * no);
  if (quat_ >= 0) normalize_quaternions(y, n, no, quat_);
}

namespace {

std::string shape_text(const std::vector<std::int64_t>& s) {
  std::string t = "[";
  for (std::size_t i = 0; i < s.size(); ++i) t += (i ? ", " : "") + std::to_string(s[i]);
  return t + "]";
}

// The parameter `name` of `w`, which must have `shape`.
const std::vector<float>& param(const Weights& w, const std::string& name,
                                const std::vector<std::int64_t>& shape, const std::string& where) {
  const auto it = w.find(name);
  if (it == w.end()) fail(where, "no parameter '" + name + "' (the architecture needs it)");
  if (it->second.shape != shape)
    fail(where, "parameter '" + name + "' has shape " + shape_text(it->second.shape) +
                    ", the architecture needs " + shape_text(shape));
  return it->second.data;
}

std::vector<int> iota(int begin, int end) {
  std::vector<int> v;
  for (int i = begin; i < end; ++i) v.push_back(i);
  return v;
}

inline float prelu(float v, float slope) {
  return v > 0.0f ? v : slope * v;
}

}  // namespace

InferenceMlp build_mlp(const Json& cfg, const Weights& w, const std::string& prefix, int prefix_dim,
                       int var, int suffix, int out, int quat_offset, const std::string& where) {
  const std::string type = cfg.value("type", std::string("mlp"));
  const std::string act = cfg.value("activation", std::string("prelu"));
  if (type != "mlp" && type != "residual") fail(where, "type must be mlp or residual");
  if (act != "prelu" && act != "leaky_relu") fail(where, "activation must be prelu or leaky_relu");
  const bool residual = type == "residual", prelu_act = act == "prelu";
  const double p = cfg.value("dropout", 0.0);
  std::vector<int> dl;
  if (cfg.contains("dropout_layers")) dl = cfg.at("dropout_layers").get<std::vector<int>>();
  const auto hidden = cfg.at("hidden").get<std::vector<int>>();
  if (hidden.empty()) fail(where, prefix + ": inference needs at least one hidden layer");
  const int in0 = prefix_dim + var + suffix;
  const std::vector<int> var_cols = iota(prefix_dim, prefix_dim + var);
  std::vector<int> const_cols = iota(0, prefix_dim);
  for (int i = prefix_dim + var; i < in0; ++i) const_cols.push_back(i);
  auto slope = [&](const std::string& name) {
    return prelu_act ? param(w, prefix + name + ".weight", {1}, where)[0] : 0.01f;
  };
  std::vector<InferenceMlp::Block> blocks;
  int d = in0;
  for (std::size_t i = 0; i < hidden.size(); ++i) {
    const int h = hidden[i];
    const std::string n = std::to_string(i);
    InferenceMlp::Block b;
    const auto& w1 = param(w, prefix + "l" + n + ".weight", {h, d}, where);
    const auto& b1 = param(w, prefix + "l" + n + ".bias", {h}, where);
    if (i == 0) {
      b.l1_var = DenseLayer(w1.data(), d, var_cols, nullptr, h);
      b.l1_const = DenseLayer(w1.data(), d, const_cols, b1.data(), h);
    } else {
      b.l1_var = DenseLayer(w1.data(), d, iota(0, d), b1.data(), h);
    }
    b.slope1 = slope("a" + n);
    if (residual) {
      const auto& w2 = param(w, prefix + "m" + n + ".weight", {h, h}, where);
      const auto& b2 = param(w, prefix + "m" + n + ".bias", {h}, where);
      b.l2 = DenseLayer(w2.data(), h, iota(0, h), b2.data(), h);
      b.slope2 = slope("b" + n);
      if (d != h) {
        const auto& ws = param(w, prefix + "s" + n + ".weight", {h, d}, where);
        if (i == 0) {
          b.skip_var = DenseLayer(ws.data(), d, var_cols, nullptr, h);
          b.skip_const = DenseLayer(ws.data(), d, const_cols, nullptr, h);
        } else {
          b.skip_var = DenseLayer(ws.data(), d, iota(0, d), nullptr, h);
        }
      } else {
        b.identity_skip = true;
      }
    }
    b.dropout = p > 0 && std::find(dl.begin(), dl.end(), static_cast<int>(i)) != dl.end();
    blocks.push_back(std::move(b));
    d = h;
  }
  const auto& wo = param(w, prefix + "out.weight", {out, d}, where);
  const auto& bo = param(w, prefix + "out.bias", {out}, where);
  DenseLayer last(wo.data(), d, iota(0, d), bo.data(), out);
  return InferenceMlp(std::move(blocks), std::move(last), residual, p, quat_offset, prefix_dim, var,
                      suffix);
}

InferenceEncoder::InferenceEncoder(const Json& cfg, const Weights& w, const std::string& prefix,
                                   int channels, int height, int width, const std::string& where) {
  int c = channels, h = height, wd = width, i = 0;
  for (const Json& l : cfg.at("convs")) {
    Conv cv;
    cv.in = c;
    cv.out = l.at("out").get<int>();
    cv.k = l.at("kernel").get<int>();
    cv.stride = l.value("stride", 1);
    cv.h = h;
    cv.w = wd;
    const std::string n = prefix + "conv" + std::to_string(i);
    cv.weight = param(w, n + ".weight", {cv.out, c, cv.k, cv.k}, where);
    cv.bias = param(w, n + ".bias", {cv.out}, where);
    cv.slope = param(w, prefix + "cact" + std::to_string(i) + ".weight", {1}, where)[0];
    h = ((h - cv.k) / cv.stride + 1) / 2;
    wd = ((wd - cv.k) / cv.stride + 1) / 2;
    if (h < 1 || wd < 1) fail(where, "encoder layers shrink the grid to nothing");
    c = cv.out;
    convs_.push_back(std::move(cv));
    ++i;
  }
  int in = c * h * wd;
  const auto fc = cfg.at("fc").get<std::vector<int>>();
  if (fc.empty()) fail(where, "encoder needs at least one fc layer");
  for (std::size_t j = 0; j < fc.size(); ++j) {
    Fc f;
    f.in = in;
    f.out = fc[j];
    const std::string n = prefix + "fc" + std::to_string(j);
    f.weight = param(w, n + ".weight", {f.out, in}, where);
    f.bias = param(w, n + ".bias", {f.out}, where);
    if (j + 1 < fc.size())
      f.slope = param(w, prefix + "fact" + std::to_string(j) + ".weight", {1}, where)[0];
    in = f.out;
    fcs_.push_back(std::move(f));
  }
  out_dim_ = in;
}

std::vector<float> InferenceEncoder::encode(const std::vector<float>& chw) const {
  using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  std::vector<float> x = chw, cols, y;
  for (const Conv& cv : convs_) {
    const int oh = (cv.h - cv.k) / cv.stride + 1, ow = (cv.w - cv.k) / cv.stride + 1;
    const int kk = cv.in * cv.k * cv.k, np = oh * ow;
    // im2col: row (c, ky, kx), column (oy, ox); then one GEMM for every output channel.
    cols.assign(static_cast<std::size_t>(kk) * np, 0.0f);
    for (int c = 0; c < cv.in; ++c)
      for (int ky = 0; ky < cv.k; ++ky)
        for (int kx = 0; kx < cv.k; ++kx) {
          float* row = cols.data() + static_cast<std::size_t>((c * cv.k + ky) * cv.k + kx) * np;
          for (int oy = 0; oy < oh; ++oy)
            for (int ox = 0; ox < ow; ++ox)
              row[oy * ow + ox] =
                  x[(static_cast<std::size_t>(c) * cv.h + oy * cv.stride + ky) * cv.w +
                    ox * cv.stride + kx];
        }
    y.assign(static_cast<std::size_t>(cv.out) * np, 0.0f);
    Eigen::Map<const RowMajor> W(cv.weight.data(), cv.out, kk), X(cols.data(), kk, np);
    Eigen::Map<RowMajor> Y(y.data(), cv.out, np);
    Y.noalias() = W * X;
    const int ph = oh / 2, pw = ow / 2;
    std::vector<float> pooled(static_cast<std::size_t>(cv.out) * ph * pw);
    for (int o = 0; o < cv.out; ++o) {
      const float* m = y.data() + static_cast<std::size_t>(o) * np;
      for (int py = 0; py < ph; ++py)
        for (int px = 0; px < pw; ++px) {
          // (a learned PReLU slope may be negative: activate, then take the maximum)
          const float b = cv.bias[o], a = cv.slope;
          const int i0 = (2 * py) * ow + 2 * px, i1 = i0 + ow;
          pooled[(static_cast<std::size_t>(o) * ph + py) * pw + px] =
              std::max(std::max(prelu(m[i0] + b, a), prelu(m[i0 + 1] + b, a)),
                       std::max(prelu(m[i1] + b, a), prelu(m[i1 + 1] + b, a)));
        }
    }
    x = std::move(pooled);
  }
  for (std::size_t j = 0; j < fcs_.size(); ++j) {
    const Fc& f = fcs_[j];
    std::vector<float> o(static_cast<std::size_t>(f.out));
    Eigen::Map<const RowMajor> W(f.weight.data(), f.out, f.in);
    Eigen::Map<const Eigen::VectorXf> X(x.data(), f.in), B(f.bias.data(), f.out);
    Eigen::Map<Eigen::VectorXf> Y(o.data(), f.out);
    Y.noalias() = W * X;
    Y += B;
    if (j + 1 < fcs_.size())
      for (float& v : o) v = prelu(v, f.slope);
    x = std::move(o);
  }
  return x;
}

}  // namespace mpcmpnet::nnimpl
