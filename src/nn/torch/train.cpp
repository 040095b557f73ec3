// `mpcmpnet train`: see include/mpcmpnet/nn/train.hpp and docs/NETWORKS.md.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <tuple>
#include <utility>

#include "mpcmpnet/core/checked.hpp"
#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/core/progress.hpp"
#include "mpcmpnet/core/timer.hpp"
#include "mpcmpnet/nn/models.hpp"
#include "mpcmpnet/nn/torch.hpp"
#include "mpcmpnet/nn/train.hpp"

#include "mpcmpnet/nn/dagger.hpp"
#include "networks.hpp"

namespace mpcmpnet {

namespace fs = std::filesystem;
using namespace nnimpl;

namespace {

struct GData {
  torch::Tensor x, g, y, w;  // normalised states [N, nx]; world index [N] (int64)
  std::int64_t size() const { return w.defined() ? w.size(0) : 0; }
};
struct CData {
  torch::Tensor x, g, y, w;  // normalised states; normalised (control, hold time) [N, nu + 1]
  std::int64_t size() const { return w.defined() ? w.size(0) : 0; }
};
struct DData {
  torch::Tensor x, g, label, w;  // label: scaled time-to-go [N]
  std::vector<PairKind> kind;
  std::vector<double> seconds;
  std::int64_t size() const { return w.defined() ? w.size(0) : 0; }
};

torch::Tensor rows_tensor(const SystemInfo& s, const std::vector<double>& v) {
  const int n = static_cast<int>(v.size() / static_cast<std::size_t>(s.nx));
  torch::Tensor t = torch::empty({n, s.nx}, torch::kFloat32);
  normalize_rows(s, v.data(), n, t.data_ptr<float>());
  return t;
}
torch::Tensor control_tensor(const SystemInfo& s, const std::vector<double>& v) {
  const int n = static_cast<int>(v.size() / static_cast<std::size_t>(s.nu + 1));
  torch::Tensor t = torch::empty({n, s.nu + 1}, torch::kFloat32);
  normalize_controls(s, v.data(), n, t.data_ptr<float>());
  return t;
}
torch::Tensor world_tensor(const std::vector<int>& ids, const std::map<int, std::int64_t>& index) {
  torch::Tensor t = torch::empty({static_cast<long>(ids.size())}, torch::kInt64);
  auto* d = t.data_ptr<std::int64_t>();
  for (std::size_t i = 0; i < ids.size(); ++i) d[i] = index.at(ids[i]);
  return t;
}

// Encodes each distinct world of the batch once and gathers the encodings per sample.
torch::Tensor encode_batch(Encoder& enc, const torch::Tensor& worlds, const torch::Tensor& wb) {
  const auto* w = wb.data_ptr<std::int64_t>();
  const std::int64_t B = wb.size(0);
  std::vector<std::int64_t> map(static_cast<std::size_t>(worlds.size(0)), -1), uniq,
      local(static_cast<std::size_t>(B));
  for (std::int64_t b = 0; b < B; ++b) {
    auto& m = map[static_cast<std::size_t>(w[b])];
    if (m < 0) {
      m = static_cast<std::int64_t>(uniq.size());
      uniq.push_back(w[b]);
    }
    local[static_cast<std::size_t>(b)] = m;
  }
  torch::Tensor z = enc->forward(worlds.index_select(0, torch::tensor(uniq, torch::kInt64)));
  return z.index_select(0, torch::tensor(local, torch::kInt64));
}

// pred − y on normalised states, angle differences wrapped (normalised angles have period 2).
torch::Tensor wrapped_difference(const torch::Tensor& pred, const torch::Tensor& y,
                                 const torch::Tensor& angle_mask) {
  const torch::Tensor d = pred - y;
  return d - 2.0 * torch::round(d * 0.5) * angle_mask;
}

torch::Tensor g_loss(const torch::Tensor& pred, const torch::Tensor& y,
                     const torch::Tensor& angle_mask) {
  return wrapped_difference(pred, y, angle_mask).pow(2).mean();
}

// The multi-hypothesis generator's loss (Guzman-Rivera et al., "Multiple choice learning",
// NeurIPS 2012; relaxed as in Rupprecht et al., ICCV 2017): each pair trains its nearest head
// (g_loss per head), every head gets `relax` of its own loss so none is left untrained, and
// the logits learn which head won (cross-entropy × `weight`). `best`: the winners' mean loss.
torch::Tensor g_loss_heads(const std::pair<torch::Tensor, torch::Tensor>& out,
                           const torch::Tensor& y, const torch::Tensor& angle_mask, double relax,
                           double weight, double* best = nullptr, double* top = nullptr) {
  const torch::Tensor l =
      wrapped_difference(out.first, y.unsqueeze(1), angle_mask).pow(2).mean(2);  // [B, K]
  const auto [lmin, win] = l.min(1);
  if (best) *best = lmin.mean().item<double>();
  if (top) *top = l.gather(1, out.second.argmax(1, true)).mean().item<double>();
  torch::Tensor loss = lmin.mean();
  if (relax > 0) loss = loss + relax * l.mean();
  if (weight > 0) loss = loss + weight * torch::nn::functional::cross_entropy(out.second, win);
  return loss;
}

struct HeadLossWeights {
  double relax = 0.05, weight = 0.01;
};

torch::Tensor permutation(std::int64_t n, std::uint64_t seed) {
  std::vector<std::int64_t> p(static_cast<std::size_t>(n));
  for (std::int64_t i = 0; i < n; ++i) p[static_cast<std::size_t>(i)] = i;
  Rng r(seed);
  for (std::int64_t i = n - 1; i > 0; --i)
    std::swap(p[static_cast<std::size_t>(i)], p[static_cast<std::size_t>(r.uniform_int(0, i))]);
  return torch::tensor(p, torch::kInt64);
}

// G's validation loss (dropout off). Several heads: the winning head's loss (the training
// objective's), and in *top the most probable head's (what predict_next returns).
double eval_g(Net& net, const torch::Tensor& worlds, const GData& d, const torch::Tensor& am,
              double* top = nullptr) {
  torch::NoGradGuard ng;
  double sum = 0, sum_top = 0;
  const std::int64_t n = d.size();
  for (std::int64_t a = 0; a < n; a += 4096) {
    const std::int64_t b = std::min(n, a + 4096);
    torch::Tensor z = encode_batch(net->enc_g, worlds, d.w.slice(0, a, b));
    const auto w = static_cast<double>(b - a);
    if (net->heads > 1) {
      double best = 0, t = 0;
      g_loss_heads(net->generate_heads(z, d.x.slice(0, a, b), d.g.slice(0, a, b), DropMode::kOff),
                   d.y.slice(0, a, b), am, 0, 0, &best, &t);
      sum += best * w;
      sum_top += t * w;
    } else {
      torch::Tensor p = net->generate(z, d.x.slice(0, a, b), d.g.slice(0, a, b));
      const double v = g_loss(p, d.y.slice(0, a, b), am).item<double>();
      sum += v * w;
      sum_top += v * w;
    }
  }
  if (top) *top = n ? sum_top / static_cast<double>(n) : 0.0;
  return n ? sum / static_cast<double>(n) : 0.0;
}

// C's validation loss (dropout off): MSE on the normalised rows; several heads, the winning
// head's (as eval_g).
double eval_c(Net& net, const torch::Tensor& worlds, const CData& d, const torch::Tensor& zero) {
  torch::NoGradGuard ng;
  double sum = 0;
  const std::int64_t n = d.size();
  for (std::int64_t a = 0; a < n; a += 4096) {
    const std::int64_t b = std::min(n, a + 4096);
    torch::Tensor z = encode_batch(net->enc_c, worlds, d.w.slice(0, a, b));
    const torch::Tensor x = d.x.slice(0, a, b), g = d.g.slice(0, a, b), y = d.y.slice(0, a, b);
    double v = 0;
    if (net->controller_heads > 1)
      g_loss_heads(net->control_heads(z, x, g, DropMode::kOff), y, zero, 0, 0, &v);
    else
      v = g_loss(net->controls(z, x, g), y, zero).item<double>();
    sum += v * static_cast<double>(b - a);
  }
  return n ? sum / static_cast<double>(n) : 0.0;
}

double eval_d(Net& net, const torch::Tensor& worlds, const DData& d, std::vector<double>* pred) {
  torch::NoGradGuard ng;
  double sum = 0;
  const std::int64_t n = d.size();
  if (pred) pred->clear();
  for (std::int64_t a = 0; a < n; a += 4096) {
    const std::int64_t b = std::min(n, a + 4096);
    torch::Tensor z = encode_batch(net->enc_d, worlds, d.w.slice(0, a, b));
    torch::Tensor p = net->score(z, d.x.slice(0, a, b), d.g.slice(0, a, b));
    sum += torch::smooth_l1_loss(p, d.label.slice(0, a, b)).item<double>() *
           static_cast<double>(b - a);
    if (pred) {
      p = p.contiguous();
      pred->insert(pred->end(), p.data_ptr<float>(), p.data_ptr<float>() + (b - a));
    }
  }
  return n ? sum / static_cast<double>(n) : 0.0;
}

std::vector<torch::Tensor> params_with_prefix(Net& net, const std::vector<std::string>& prefixes) {
  std::vector<torch::Tensor> out;
  for (auto& p : net->named_parameters(true))
    for (const auto& pre : prefixes)
      if (p.key().rfind(pre, 0) == 0) out.push_back(p.value());
  return out;
}

std::string fmt(const char* f, double a, double b = 0, double c = 0, double d = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b, c, d);
  return buf;
}

}  // namespace

TrainSummary train_models(const TrainOptions& o) {
  Stopwatch clock;
  if (o.out_dir.empty()) fail("--out", "required");
  if (o.epochs < 1) fail("--epochs", "must be >= 1");
  if (o.batch < 1) fail("--batch", "must be >= 1");
  if (!(o.lr > 0)) fail("--lr", "must be positive");
  set_torch_threads(o.threads);
  // The extra pairs first: a wrong folder fails before the dataset loads.
  std::vector<PairSet> extra_sets;
  std::vector<Json> extra_meta(o.extra_pairs.size());
  for (std::size_t k = 0; k < o.extra_pairs.size(); ++k)
    extra_sets.push_back(read_generator_pairs(o.extra_pairs[k], o.system, &extra_meta[k]));
  const ExpertDataset ds = load_expert_dataset(o.data_dir);
  if (ds.system != o.system)
    fail(o.data_dir, "dataset is for '" + ds.system + "', --system is '" + o.system + "'");
  const SystemInfo si = system_info(o.system);
  // --init-from: its model.json's architecture is the base of --arch, its time_scale D's.
  Json init_meta;
  if (!o.init_from.empty()) {
    const std::string mj = (fs::path(o.init_from) / "model.json").string();
    if (!fs::exists(mj)) fail("--init-from", o.init_from + " has no model.json");
    init_meta = read_json_file(mj);
    if (init_meta.value("system", std::string()) != o.system)
      fail("--init-from", o.init_from + " is a model for '" +
                              init_meta.value("system", std::string("?")) + "', --system is '" +
                              o.system + "'");
    if (!init_meta.contains("architecture") || !init_meta.at("architecture").is_object())
      fail("--init-from", mj + " has no architecture");
  }
  const Json arch = o.init_from.empty()
                        ? resolve_architecture(o.system, o.architecture)
                        : merge_architecture(init_meta.at("architecture"), o.architecture);
  bool train_g = true, train_d = true, train_c = arch.contains("controller");
  if (!o.parts.empty()) {
    train_g = train_d = train_c = false;
    for (const std::string& p : o.parts) {
      if (p == "generator")
        train_g = true;
      else if (p == "discriminator")
        train_d = true;
      else if (p == "controller" && arch.contains("controller"))
        train_c = true;
      else if (p == "controller")
        fail("--train", "the architecture has no controller (add --arch '{\"controller\":{}}')");
      else
        fail("--train",
             "unknown network '" + p + "' (expected generator, discriminator, controller)");
    }
  }
  TrainingPairs pairs = make_training_pairs(ds, o.pairs);
  Json extra = Json::array();  // the extra pairs' folders, hashes and counts
  for (std::size_t k = 0; k < extra_sets.size(); ++k) {
    const PairSet& e = extra_sets[k];
    const std::string& dir = o.extra_pairs[k];
    // Chains ran from training paths only: the validation paths must be the same ones.
    const Json split = extra_meta[k].value("split", Json());
    if (!split.is_object() || split.value("val_fraction", -1.0) != pairs.options.val_fraction ||
        split.value("seed", std::uint64_t{0}) != pairs.options.seed)
      fail(dir, "made with another validation split (" + split.dump() +
                    ") than this training's (val_fraction " +
                    format_number(pairs.options.val_fraction) + ", seed " +
                    std::to_string(pairs.options.seed) + ")");
    for (int w : e.g_world)
      if (!ds.voxels.count(w))
        fail(dir,
             "pairs in world " + std::to_string(w) + ", which " + o.data_dir + " does not have");
    PairSet& t = pairs.train;
    t.g_state.insert(t.g_state.end(), e.g_state.begin(), e.g_state.end());
    t.g_goal.insert(t.g_goal.end(), e.g_goal.begin(), e.g_goal.end());
    t.g_target.insert(t.g_target.end(), e.g_target.begin(), e.g_target.end());
    t.g_world.insert(t.g_world.end(), e.g_world.begin(), e.g_world.end());
    std::vector<std::string> files;
    for (const char* f : {"g_state", "g_goal", "g_target", "g_world"})
      files.push_back(dir + "/" + f + ".npy");
    char hex[24];
    std::snprintf(hex, sizeof hex, "%016llx",
                  static_cast<unsigned long long>(fnv1a64_files(files)));
    extra.push_back({{"dir", dir}, {"hash", hex}, {"pairs", e.generator_size()}});
  }
  if (pairs.train.generator_size() == 0) fail(o.data_dir, "no training paths (role train, solved)");
  if (pairs.val.generator_size() == 0)
    fail(o.data_dir, "no validation paths: the dataset is too small for val_fraction " +
                         std::to_string(pairs.options.val_fraction));
  double cost_sum = 0;
  int cost_n = 0;
  for (const auto& p : ds.paths)
    if (!p.test) cost_sum += p.cost, ++cost_n;
  const double time_scale = !init_meta.is_null() ? init_meta.value("time_scale", 1.0)
                            : cost_n             ? std::max(1e-3, cost_sum / cost_n)
                                                 : 1.0;

  // Worlds [W, C, H, W] and the pairs as normalised tensors.
  std::map<int, std::int64_t> windex;
  std::vector<torch::Tensor> wl;
  for (const auto& [id, vox] : ds.voxels) {
    windex[id] = static_cast<std::int64_t>(wl.size());
    wl.push_back(voxels_to_tensor(si, vox));
  }
  const torch::Tensor worlds = torch::stack(wl);
  auto gdata = [&](const PairSet& s) {
    return GData{rows_tensor(si, s.g_state), rows_tensor(si, s.g_goal), rows_tensor(si, s.g_target),
                 world_tensor(s.g_world, windex)};
  };
  auto ddata = [&](const PairSet& s) {
    DData d{rows_tensor(si, s.d_state),
            rows_tensor(si, s.d_goal),
            torch::empty({0}),
            world_tensor(s.d_world, windex),
            s.d_kind,
            s.d_label};
    std::vector<float> l(s.d_label.size());
    for (std::size_t i = 0; i < l.size(); ++i) l[i] = static_cast<float>(s.d_label[i] / time_scale);
    d.label = torch::tensor(l, torch::kFloat32);
    return d;
  };
  auto cdata = [&](const PairSet& s) {
    return CData{rows_tensor(si, s.c_state), rows_tensor(si, s.c_goal),
                 control_tensor(si, s.c_target), world_tensor(s.c_world, windex)};
  };
  const GData gtr = gdata(pairs.train), gva = gdata(pairs.val);
  const DData dtr = ddata(pairs.train), dva = ddata(pairs.val);
  std::vector<float> am(static_cast<std::size_t>(si.nx));
  for (int i = 0; i < si.nx; ++i)
    am[static_cast<std::size_t>(i)] = si.angle[static_cast<std::size_t>(i)] ? 1.0f : 0.0f;
  const torch::Tensor angle_mask = torch::tensor(am, torch::kFloat32);

  // Naive baselines on the same validation pairs.
  const double base_current = g_loss(gva.x, gva.y, angle_mask).item<double>();
  const double base_goal = g_loss(gva.g, gva.y, angle_mask).item<double>();

  torch::manual_seed(o.seed);
  Net net = make_net(si, arch);
  if (!o.init_from.empty()) {
    const std::string wf =
        (fs::path(o.init_from) / init_meta.value("weights", std::string(kWeightsFile))).string();
    if (!wf.ends_with(".safetensors"))
      fail("--init-from", o.init_from + " holds libtorch weights: export it as a folder first");
    const Weights w = read_weights(wf);
    torch::NoGradGuard ng;
    int copied = 0;
    for (auto& p : net->named_parameters(true)) {
      const auto it = w.find(p.key());
      if (it == w.end()) continue;
      std::vector<std::int64_t> shape(it->second.shape.begin(), it->second.shape.end());
      if (p.value().sizes() != torch::IntArrayRef(shape))
        fail(wf, "parameter " + p.key() + " has another shape than this architecture's");
      p.value().copy_(
          torch::from_blob(const_cast<float*>(it->second.data.data()), shape, torch::kFloat32));
      ++copied;
    }
    if (copied == 0) fail(wf, "no parameter fits this architecture");
  }
  HeadLossWeights head_loss;
  {
    const Json& g = arch.at("generator");
    head_loss.relax = g.value("wta_relax", head_loss.relax);
    head_loss.weight = g.value("head_loss_weight", head_loss.weight);
    if (!(head_loss.relax >= 0 && head_loss.relax <= 1) || !(head_loss.weight >= 0))
      fail("--arch", "generator.wta_relax must be in [0, 1] and head_loss_weight >= 0");
  }
  Net best = make_net(si, arch);
  copy_parameters(best, net, {""});
  const std::vector<std::string> gparts{"enc_g.", "gen."}, dparts{"enc_d.", "disc."},
      cparts{"enc_c.", "ctrl."};
  torch::optim::Adam opt_g(params_with_prefix(net, gparts), torch::optim::AdamOptions(o.lr));
  torch::optim::Adam opt_d(params_with_prefix(net, dparts), torch::optim::AdamOptions(o.lr));
  // The controller (architecture part "controller"): its pairs, loss weights and optimiser.
  const bool with_c = net->has_controller() && train_c;
  CData ctr, cva;
  HeadLossWeights c_head_loss;
  const torch::Tensor c_zero = torch::zeros({si.nu + 1}, torch::kFloat32);
  std::unique_ptr<torch::optim::Adam> opt_c;
  double c_base = 0;  // validation loss of predicting the middle of the box and hold range
  if (with_c) {
    ctr = cdata(pairs.train);
    cva = cdata(pairs.val);
    if (ctr.size() == 0 || cva.size() == 0) fail(o.data_dir, "no controller pairs");
    const Json& c = arch.at("controller");
    c_head_loss.relax = c.value("wta_relax", c_head_loss.relax);
    c_head_loss.weight = c.value("head_loss_weight", c_head_loss.weight);
    if (!(c_head_loss.relax >= 0 && c_head_loss.relax <= 1) || !(c_head_loss.weight >= 0))
      fail("--arch", "controller.wta_relax must be in [0, 1] and head_loss_weight >= 0");
    opt_c = std::make_unique<torch::optim::Adam>(params_with_prefix(net, cparts),
                                                 torch::optim::AdamOptions(o.lr));
    c_base = cva.y.pow(2).mean().item<double>();
  }

  Json fingerprint = {{"system", o.system},
                      {"dataset_hash", ds.hash_hex()},
                      {"architecture", arch},
                      {"pairs", pairs.options.to_json()},
                      {"batch", o.batch},
                      {"lr", o.lr},
                      {"lr_step_epochs", o.lr_step_epochs},
                      {"seed", o.seed},
                      {"max_d_steps_per_epoch", o.max_d_steps_per_epoch}};
  if (!o.init_from.empty()) {
    fingerprint["init_from"] = o.init_from;
    fingerprint["parts"] = o.parts;
  }
  if (!extra.empty()) fingerprint["extra_pairs"] = extra;
  fs::create_directories(o.out_dir);
  const std::string ckpt = (fs::path(o.out_dir) / "checkpoint.pt").string();
  const std::string weights = (fs::path(o.out_dir) / kWeightsFile).string();
  Json history = Json::array(), initial;
  double best_g = std::numeric_limits<double>::infinity(), best_d = best_g;
  int best_g_epoch = 0, best_d_epoch = 0, start_epoch = 0;
  double best_c = std::numeric_limits<double>::infinity();
  int best_c_epoch = 0;
  double best_d_spearman = 0;
  TrainSummary summary;

  if (fs::exists(ckpt) && !o.fresh) {
    Json st;
    try {
      torch::serialize::InputArchive a;
      a.load_from(ckpt);
      c10::IValue v;
      a.read("state", v);
      st = Json::parse(v.toStringRef());
      if (st.at("fingerprint") != fingerprint)
        fail(ckpt, "checkpoint was made with different settings or data (" +
                       st.at("fingerprint").dump() + "); use --fresh to start over");
      torch::serialize::InputArchive an, ag, ad;
      a.read("net", an);
      net->load(an);
      a.read("opt_g", ag);
      opt_g.load(ag);
      a.read("opt_d", ad);
      opt_d.load(ad);
      if (opt_c) {
        torch::serialize::InputArchive ac;
        a.read("opt_c", ac);
        opt_c->load(ac);
      }
    } catch (const c10::Error& e) {
      fail(ckpt, std::string("unreadable checkpoint (") + e.what_without_backtrace() +
                     "); use --fresh to start over");
    }
    history = st.at("history");
    initial = st.value("initial", Json());
    start_epoch = st.at("epoch").get<int>();
    best_g = st.at("best_g").get<double>();
    best_d = st.at("best_d").get<double>();
    best_g_epoch = st.at("best_g_epoch").get<int>();
    best_d_epoch = st.at("best_d_epoch").get<int>();
    best_d_spearman = st.value("best_d_spearman", 0.0);
    if (st.contains("best_c") && st.at("best_c").is_number()) {
      best_c = st.at("best_c").get<double>();
      best_c_epoch = st.value("best_c_epoch", 0);
    }
    if (fs::exists(weights))
      load_net_checked(best, weights);
    else
      copy_parameters(best, net, {""});
    summary.resumed = true;
    std::fprintf(stderr, "resuming %s from epoch %d\n", o.out_dir.c_str(), start_epoch);
  }

  auto spearman_val = [&](Net& n) {
    std::vector<double> pred;
    eval_d(n, worlds, dva, &pred);
    std::vector<double> p, t;
    for (std::size_t i = 0; i < pred.size(); ++i)
      if (dva.kind[i] == PairKind::kPath) p.push_back(pred[i]), t.push_back(dva.seconds[i]);
    return spearman(p, t);
  };
  if (initial.is_null()) {
    net->eval();
    initial = {{"g_val", eval_g(net, worlds, gva, angle_mask)},
               {"d_val", eval_d(net, worlds, dva, nullptr)},
               {"d_val_spearman", spearman_val(net)}};
    if (with_c) initial["c_val"] = eval_c(net, worlds, cva, c_zero);
  }

  const std::int64_t B = o.batch;
  const std::int64_t g_steps = train_g ? (gtr.size() + B - 1) / B : 0;
  std::int64_t d_steps = train_d ? (dtr.size() + B - 1) / B : 0;
  if (o.max_d_steps_per_epoch > 0)
    d_steps = std::min<std::int64_t>(d_steps, o.max_d_steps_per_epoch);
  const std::int64_t c_steps = with_c ? (ctr.size() + B - 1) / B : 0;
  const int todo = std::max(0, o.epochs - start_epoch);
  Progress progress("train " + o.system,
                    static_cast<std::size_t>(todo * (g_steps + d_steps + c_steps)), o.progress);
  double g_time = 0, d_time = 0;
  std::int64_t g_done = 0, d_done = 0;

  auto write_outputs = [&](const Json& metrics) {
    write_file_atomic((fs::path(o.out_dir) / "metrics.json").string(), metrics.dump(1) + "\n");
    write_file_atomic((fs::path(o.out_dir) / "loss.svg").string(), loss_curve_svg(metrics));
    Json meta = model_metadata(si, arch);
    meta["time_scale"] = time_scale;
    meta["dataset"] = {{"dir", o.data_dir},
                       {"hash", ds.hash_hex()},
                       {"hash_kind", "fnv1a64 of arrays/*.npy sorted by name"},
                       {"paths", ds.paths.size()}};
    meta["pairs"] = pairs.summary();
    if (!extra.empty()) meta["extra_pairs"] = extra;
    meta["metrics"] = {
        {"best_g_epoch", best_g_epoch},       {"best_g_val", best_g},
        {"best_d_epoch", best_d_epoch},       {"best_d_val", best_d},
        {"d_val_spearman", best_d_spearman},  {"g_val_next_equals_current", base_current},
        {"g_val_next_equals_goal", base_goal}};
    if (with_c) {
      meta["metrics"]["best_c_epoch"] = best_c_epoch;
      meta["metrics"]["best_c_val"] = best_c;
      meta["metrics"]["c_val_middle"] = c_base;
    }
    if (!o.init_from.empty()) meta["init_from"] = {{"dir", o.init_from}, {"trained", o.parts}};
    meta["training"] = {{"command", o.command_line},
                        {"epochs", static_cast<int>(history.size())},
                        {"batch", o.batch},
                        {"lr", o.lr},
                        {"seed", o.seed},
                        {"threads", o.threads}};
    write_file_atomic((fs::path(o.out_dir) / "model.json").string(), meta.dump(1) + "\n");
  };
  auto metrics_json = [&]() {
    Json j = Json{
        {"system", o.system},
        {"epochs", history},
        {"initial", initial},
        {"baselines",
         {{"g_val_next_equals_current", base_current}, {"g_val_next_equals_goal", base_goal}}},
        {"best",
         {{"g_epoch", best_g_epoch},
          {"g_val", best_g},
          {"d_epoch", best_d_epoch},
          {"d_val", best_d},
          {"d_val_spearman", best_d_spearman}}},
        {"pairs", pairs.summary()},
        {"time_scale_s", time_scale},
        {"dataset_hash", ds.hash_hex()},
        {"command", o.command_line},
        {"loss_g", net->heads > 1 ? "MSE on normalised states, angle differences wrapped, of the "
                                    "winning head (g_val), plus wta_relax x every head's and "
                                    "head_loss_weight x the logits' cross-entropy"
                                  : "MSE on normalised states, angle differences wrapped"},
        {"loss_d", "smooth-L1 (beta 1) on time-to-go / time_scale_s"}};
    if (with_c) {
      j["best"]["c_epoch"] = best_c_epoch;
      j["best"]["c_val"] = best_c;
      j["baselines"]["c_val_middle"] = c_base;
      j["loss_c"] =
          "MSE on (control, hold time) mapped to [-1, 1]" +
          std::string(net->controller_heads > 1 ? ", of the winning head, plus wta_relax x every "
                                                  "head's and head_loss_weight x the logits' "
                                                  "cross-entropy"
                                                : "");
    }
    return j;
  };

  double val_g = 0, val_g_top = 0, val_d = 0, val_sp = 0;
  bool evaluated = false;
  for (int epoch = start_epoch; epoch < o.epochs; ++epoch) {
    Stopwatch ep_clock;
    torch::manual_seed(derive_seed(o.seed, {static_cast<std::uint64_t>(epoch), 11}));
    const double lr = o.lr * std::pow(0.9, o.lr_step_epochs > 0 ? epoch / o.lr_step_epochs : 0);
    for (auto* opt : {&opt_g, &opt_d})
      for (auto& group : opt->param_groups())
        static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
    net->train();
    char note[160];
    // One pass of `steps` batches over a fresh permutation of `rows` pairs (stream `k`);
    // loss(idx) is the batch's loss. Returns the mean loss per pair.
    auto pass = [&](std::int64_t rows, std::int64_t steps, std::uint64_t k,
                    torch::optim::Optimizer& opt, const char* name, const auto& loss_of) {
      const torch::Tensor perm =
          permutation(rows, derive_seed(o.seed, {static_cast<std::uint64_t>(epoch), k}));
      double sum = 0;
      std::int64_t n = 0;
      for (std::int64_t s = 0; s < steps; ++s) {
        const torch::Tensor idx = perm.slice(0, s * B, std::min(rows, (s + 1) * B));
        torch::Tensor loss = loss_of(idx);
        opt.zero_grad();
        loss.backward();
        opt.step();
        sum += loss.item<double>() * static_cast<double>(idx.size(0));
        n += idx.size(0);
        std::snprintf(note, sizeof note, "epoch %d/%d  %s %.5f", epoch + 1, o.epochs, name,
                      sum / static_cast<double>(n));
        progress.advance(1, note);
      }
      return std::pair<double, std::int64_t>(sum, n);
    };
    Stopwatch tg;
    const auto [g_sum, g_n] = pass(gtr.size(), g_steps, 1, opt_g, "G", [&](const torch::Tensor& i) {
      torch::Tensor z = encode_batch(net->enc_g, worlds, gtr.w.index_select(0, i));
      const torch::Tensor xb = gtr.x.index_select(0, i), gb = gtr.g.index_select(0, i),
                          yb = gtr.y.index_select(0, i);
      return net->heads > 1 ? g_loss_heads(net->generate_heads(z, xb, gb, DropMode::kTorch), yb,
                                           angle_mask, head_loss.relax, head_loss.weight)
                            : g_loss(net->generate(z, xb, gb, DropMode::kTorch), yb, angle_mask);
    });
    g_time += tg.seconds();
    g_done += g_steps;
    Stopwatch td;
    const auto [d_sum, d_n] = pass(dtr.size(), d_steps, 2, opt_d, "D", [&](const torch::Tensor& i) {
      torch::Tensor z = encode_batch(net->enc_d, worlds, dtr.w.index_select(0, i));
      torch::Tensor pred = net->score(z, dtr.x.index_select(0, i), dtr.g.index_select(0, i));
      return torch::smooth_l1_loss(pred, dtr.label.index_select(0, i));
    });
    d_time += td.seconds();
    d_done += d_steps;
    double c_sum = 0;
    std::int64_t c_n = 0;
    if (with_c)
      std::tie(c_sum, c_n) = pass(ctr.size(), c_steps, 3, *opt_c, "C", [&](const torch::Tensor& i) {
        torch::Tensor z = encode_batch(net->enc_c, worlds, ctr.w.index_select(0, i));
        const torch::Tensor xb = ctr.x.index_select(0, i), gb = ctr.g.index_select(0, i),
                            yb = ctr.y.index_select(0, i);
        return net->controller_heads > 1
                   ? g_loss_heads(net->control_heads(z, xb, gb, DropMode::kTorch), yb, c_zero,
                                  c_head_loss.relax, c_head_loss.weight)
                   : g_loss(net->controls(z, xb, gb, DropMode::kTorch), yb, c_zero);
      });
    net->eval();
    // A network that does not train keeps its first validation figures.
    if (train_g || !evaluated) val_g = eval_g(net, worlds, gva, angle_mask, &val_g_top);
    if (train_d || !evaluated)
      val_d = eval_d(net, worlds, dva, nullptr), val_sp = spearman_val(net);
    evaluated = true;
    const double gv = val_g, gv_top = val_g_top, dv = val_d, sp = val_sp;
    bool improved = false;
    if (gv < best_g) {
      best_g = gv, best_g_epoch = epoch + 1;
      copy_parameters(best, net, gparts);
      improved = true;
    }
    if (dv < best_d) {
      best_d = dv, best_d_epoch = epoch + 1, best_d_spearman = sp;
      copy_parameters(best, net, dparts);
      improved = true;
    }
    const double cv = with_c ? eval_c(net, worlds, cva, c_zero) : 0.0;
    if (with_c && cv < best_c) {
      best_c = cv, best_c_epoch = epoch + 1;
      copy_parameters(best, net, cparts);
      improved = true;
    }
    history.push_back({{"epoch", epoch + 1},
                       {"g_train", g_n ? g_sum / static_cast<double>(g_n) : 0.0},
                       {"g_val", gv},
                       {"g_val_top_head", gv_top},
                       {"d_train", d_n ? d_sum / static_cast<double>(d_n) : 0.0},
                       {"d_val", dv},
                       {"d_val_spearman", sp},
                       {"lr", lr},
                       {"seconds", ep_clock.seconds()},
                       {"g_steps_per_s", g_time > 0 ? static_cast<double>(g_done) / g_time : 0.0},
                       {"d_steps_per_s", d_time > 0 ? static_cast<double>(d_done) / d_time : 0.0}});
    if (with_c) {
      history.back()["c_train"] = c_n ? c_sum / static_cast<double>(c_n) : 0.0;
      history.back()["c_val"] = cv;
    }
    if (improved || !fs::exists(weights)) save_net_atomic(best, weights);
    // Checkpoint (atomic): current networks, optimisers and the whole training state.
    {
      const Json st = {{"fingerprint", fingerprint},
                       {"epoch", epoch + 1},
                       {"history", history},
                       {"initial", initial},
                       {"best_g", best_g},
                       {"best_d", best_d},
                       {"best_g_epoch", best_g_epoch},
                       {"best_d_epoch", best_d_epoch},
                       {"best_d_spearman", best_d_spearman},
                       {"best_c", with_c ? Json(best_c) : Json()},
                       {"best_c_epoch", best_c_epoch}};
      torch::serialize::OutputArchive a, an, ag, ad, ac;
      net->save(an);
      opt_g.save(ag);
      opt_d.save(ad);
      a.write("net", an);
      a.write("opt_g", ag);
      a.write("opt_d", ad);
      if (opt_c) {
        opt_c->save(ac);
        a.write("opt_c", ac);
      }
      a.write("state", c10::IValue(st.dump()));
      const std::string tmp = ckpt + ".tmp." + std::to_string(::getpid());
      a.save_to(tmp);
      fs::rename(tmp, ckpt);
    }
    write_outputs(metrics_json());
    if (!o.progress) {
      std::fprintf(stderr, "%s\n",
                   (fmt("epoch %.0f: G train %.5f val %.5f", epoch + 1,
                        history.back()["g_train"].get<double>(), gv) +
                    fmt("  D train %.4f val %.4f  spearman %.3f",
                        history.back()["d_train"].get<double>(), dv, sp) +
                    (with_c ? fmt("  C val %.5f", cv) : std::string()))
                       .c_str());
    }
    ++summary.epochs_run;
  }
  progress.finish();
  if (todo == 0) write_outputs(metrics_json());
  summary.epochs_done = static_cast<int>(history.size());
  summary.seconds = clock.seconds();
  summary.metrics = metrics_json();
  return summary;
}

}  // namespace mpcmpnet
