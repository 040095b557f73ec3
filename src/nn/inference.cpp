// libtorch-free MLP inference (inference.hpp). Compiled with -ffp-contract=fast (CMakeLists):
// the multiply-adds become FMAs; nothing here has to match other translation units bit for bit.
#include "inference.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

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

}  // namespace mpcmpnet::nnimpl
