// libtorch's side of NeuralModels (model_impl.hpp): the trainable networks, weights.pt,
// TorchScript modules, random initialisation and export.
#include <dlfcn.h>
#include <torch/script.h>
#include <unistd.h>

#include <filesystem>
#include <sstream>

#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/nn/models.hpp"
#include "mpcmpnet/nn/torch.hpp"
#include "mpcmpnet/systems/registry.hpp"
#include "networks.hpp"

namespace mpcmpnet {

namespace fs = std::filesystem;
using namespace nnimpl;

void set_torch_threads(int n) {
  if (n > 0) at::set_num_threads(n);
  using Fn = void (*)(int);
  if (auto f = reinterpret_cast<Fn>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) f(1);
}

// ---------------------------------------------------------------- helpers (networks.hpp)

namespace nnimpl {

torch::Tensor voxels_to_tensor(const SystemInfo& s, const std::vector<float>& v) {
  std::vector<float> chw = voxels_to_chw(s, v);
  return torch::from_blob(chw.data(), {s.channels, s.height, s.width}, torch::kFloat32).clone();
}

Net make_net(const SystemInfo& s, const Json& arch) {
  try {
    return Net(arch, s.nx, s.channels, s.height, s.width, s.quat, s.nu);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    fail("architecture", std::string("invalid: ") + e.what());
  }
}

void copy_parameters(Net& dst, const Net& src, const std::vector<std::string>& prefixes) {
  torch::NoGradGuard ng;
  auto sp = src->named_parameters(true);
  for (auto& item : dst->named_parameters(true)) {
    bool match = false;
    for (const auto& p : prefixes) match = match || item.key().rfind(p, 0) == 0;
    if (match) item.value().copy_(sp[item.key()]);
  }
}

Weights net_weights(const Net& net) {
  Weights w;
  for (const auto& p : net->named_parameters(true)) {
    const torch::Tensor t = p.value().detach().to(torch::kFloat32).contiguous();
    WeightTensor wt;
    wt.shape = t.sizes().vec();
    wt.data.assign(t.data_ptr<float>(), t.data_ptr<float>() + t.numel());
    w.emplace(p.key(), std::move(wt));
  }
  return w;
}

void set_net_weights(Net& net, const Weights& w, const std::string& where) {
  torch::NoGradGuard ng;
  for (auto& p : net->named_parameters(true)) {
    const auto it = w.find(p.key());
    if (it == w.end()) fail(where, "no parameter '" + p.key() + "' (the architecture needs it)");
    if (it->second.shape != p.value().sizes().vec()) {
      std::ostringstream os;
      os << "parameter " << p.key() << " has shape " << c10::IntArrayRef(it->second.shape)
         << ", the architecture in model.json needs " << p.value().sizes();
      fail(where, os.str());
    }
    for (float v : it->second.data)
      if (!std::isfinite(v)) fail(where, "parameter " + p.key() + " is not finite");
    p.value().copy_(torch::from_blob(const_cast<float*>(it->second.data.data()), p.value().sizes(),
                                     torch::kFloat32));
  }
}

void save_net_atomic(const Net& net, const std::string& path) {
  write_weights(path, net_weights(net));
}

void load_net_checked(Net& net, const std::string& path) {
  if (!fs::exists(path)) fail(path, "no such file");
  if (path.ends_with(".safetensors")) return set_net_weights(net, read_weights(path), path);
  // libtorch's own archive (weights.pt of models saved before the weights were torch-free).
  std::map<std::string, std::vector<std::int64_t>> expected;
  for (const auto& p : net->named_parameters(true)) expected[p.key()] = p.value().sizes().vec();
  try {
    torch::load(net, path);
  } catch (const c10::Error& e) {
    std::string what = e.what_without_backtrace();
    if (what.size() > 300) what = what.substr(0, 300) + "…";
    fail(path, "not a readable weights file for this architecture (" + what + ")");
  }
  for (const auto& p : net->named_parameters(true)) {
    if (p.value().sizes().vec() != expected[p.key()]) {
      std::ostringstream os;
      os << "parameter " << p.key() << " has shape " << p.value().sizes()
         << ", the architecture in model.json needs " << c10::IntArrayRef(expected[p.key()]);
      fail(path, os.str());
    }
    if (!torch::isfinite(p.value()).all().item<bool>())
      fail(path, "parameter " + p.key() + " is not finite");
  }
}

}  // namespace nnimpl

// ---------------------------------------------------------------- libtorch's parts

namespace {

// The extra file of an exported TorchScript module that describes the native model.
constexpr const char* kNativeModelFile = "mpcmpnet_model.json";

void copy_out(torch::Tensor y, std::int64_t n, std::int64_t width, std::vector<float>& out,
              const std::string& where, const char* what) {
  y = y.to(torch::kFloat32).contiguous();
  if (y.numel() != n * width || (width > 1 && (y.dim() != 2 || y.size(0) != n))) {
    std::ostringstream os;
    os << what << " output has shape " << y.sizes() << ", expected [" << n;
    if (width > 1) os << ", " << width;
    os << "]";
    fail(where, os.str());
  }
  out.assign(y.data_ptr<float>(), y.data_ptr<float>() + y.numel());
}

torch::Tensor rows_tensor(const float* x, int n, int nx) {
  return torch::from_blob(const_cast<float*>(x), {n, nx}, torch::kFloat32);
}

// The trainable networks.
class NetPart final : public TorchPart {
 public:
  NetPart(Net net, SystemInfo sys, double time_scale, std::string source)
      : net(std::move(net)),
        sys_(std::move(sys)),
        time_scale_(time_scale),
        source_(std::move(source)) {}
  bool jit() const override { return false; }
  void set_world(const std::vector<float>& voxels) override {
    c10::InferenceMode guard;
    const torch::Tensor v = voxels_to_tensor(sys_, voxels).unsqueeze(0);
    zg_ = net->enc_g->forward(v);
    zd_ = net->enc_d->forward(v);
  }
  void generate(const float* x, int n, const float* goal, const std::uint64_t* seed,
                std::vector<float>& out) override {
    c10::InferenceMode guard;
    const torch::Tensor xt = rows_tensor(x, n, sys_.nx),
                        g = rows_tensor(goal, 1, sys_.nx).expand({n, sys_.nx});
    torch::Tensor y;
    if (seed) {
      Rng rng(*seed);
      y = net->generate(zg_.expand({n, zg_.size(1)}), xt, g, DropMode::kMask, &rng);
    } else {
      y = net->generate(zg_.expand({n, zg_.size(1)}), xt, g, DropMode::kOff);
    }
    copy_out(y, n, sys_.nx, out, source_, "generator");
  }
  void score(const float* x, int n, const float* goal, std::vector<float>& out) override {
    c10::InferenceMode guard;
    const torch::Tensor xt = rows_tensor(x, n, sys_.nx),
                        g = rows_tensor(goal, 1, sys_.nx).expand({n, sys_.nx});
    copy_out(net->score(zd_.expand({n, zd_.size(1)}), xt, g) * time_scale_, n, 1, out, source_,
             "discriminator");
  }
  Net net;

 private:
  SystemInfo sys_;
  double time_scale_;
  std::string source_;
  torch::Tensor zg_, zd_;
};

// A TorchScript module with methods encode, generate, score (and optionally generate_mean).
class JitPart final : public TorchPart {
 public:
  JitPart(torch::jit::Module m, SystemInfo sys, std::string source)
      : m_(std::move(m)), sys_(std::move(sys)), source_(std::move(source)) {}
  bool jit() const override { return true; }
  void set_world(const std::vector<float>& voxels) override {
    c10::InferenceMode guard;
    z_ = m_.get_method("encode")({voxels_to_tensor(sys_, voxels).unsqueeze(0)}).toTensor();
  }
  void generate(const float* x, int n, const float* goal, const std::uint64_t* seed,
                std::vector<float>& out) override {
    c10::InferenceMode guard;
    const torch::Tensor xt = rows_tensor(x, n, sys_.nx).clone(),
                        g = rows_tensor(goal, 1, sys_.nx).expand({n, sys_.nx});
    torch::Tensor y;
    if (seed) {
      torch::manual_seed(*seed);  // the module's own dropout draws from torch's generator
      y = m_.get_method("generate")({z(n), xt, g}).toTensor();
    } else if (m_.find_method("generate_mean")) {
      y = m_.get_method("generate_mean")({z(n), xt, g}).toTensor();
    } else {
      // Without generate_mean the "mean" is a fixed-seed sample.
      torch::manual_seed(0);
      y = m_.get_method("generate")({z(n), xt, g}).toTensor();
    }
    copy_out(y, n, sys_.nx, out, source_, "generator");
  }
  void score(const float* x, int n, const float* goal, std::vector<float>& out) override {
    c10::InferenceMode guard;
    const torch::Tensor xt = rows_tensor(x, n, sys_.nx).clone(),
                        g = rows_tensor(goal, 1, sys_.nx).expand({n, sys_.nx});
    copy_out(m_.get_method("score")({z(n), xt, g}).toTensor().reshape({-1}), n, 1, out, source_,
             "discriminator");
  }

 private:
  torch::Tensor z(int n) const {
    std::vector<std::int64_t> sz = z_.sizes().vec();
    sz[0] = n;
    return z_.expand(sz);
  }
  torch::jit::Module m_;
  SystemInfo sys_;
  std::string source_;
  torch::Tensor z_;
};

std::unique_ptr<TorchPart> make_net_part(const NeuralModels::Impl& I) {
  Net net = make_net(I.sys, I.arch);
  set_net_weights(net, I.weights, I.source);
  net->eval();
  return std::make_unique<NetPart>(net, I.sys, I.time_scale, I.source);
}

// A native model from its networks: the weights as plain arrays, the torch-free networks (when
// the architecture allows them) and libtorch's part.
std::unique_ptr<NeuralModels::Impl> native_impl(Net net, const SystemInfo& sys, Json arch,
                                                Json meta, double time_scale,
                                                const std::string& source) {
  auto impl = std::make_unique<NeuralModels::Impl>();
  impl->sys = sys;
  impl->arch = std::move(arch);
  impl->meta = std::move(meta);
  impl->time_scale = time_scale;
  impl->source = source;
  net->eval();
  impl->weights = net_weights(net);
  if (net->gen->has_hidden_layers() && net->disc->has_hidden_layers()) impl->build_runtime(source);
  impl->torch = std::make_unique<NetPart>(net, sys, time_scale, source);
  return impl;
}

std::unique_ptr<NeuralModels::Impl> load_jit(const std::string& jit_file, const SystemInfo& sys,
                                             const std::string& system) {
  torch::jit::ExtraFilesMap extra{{kNativeModelFile, ""}};
  torch::jit::Module jmod;
  try {
    jmod = torch::jit::load(jit_file, c10::nullopt, extra);
  } catch (const std::exception& e) {
    std::string what = e.what();
    if (what.size() > 300) what = what.substr(0, 300) + "…";
    fail(jit_file, "not a loadable TorchScript module (" + what + ")");
  }
  for (const char* meth : {"encode", "generate", "score"})
    if (!jmod.find_method(meth))
      fail(jit_file, std::string("TorchScript module has no method '") + meth +
                         "' (needs encode(voxels), generate(z, x, goal), score(z, x, goal))");
  jmod.eval();
  if (extra[kNativeModelFile].empty()) {
    auto impl = std::make_unique<NeuralModels::Impl>();
    impl->sys = sys;
    impl->source = jit_file;
    impl->meta = model_metadata(sys, Json());
    impl->meta["backend"] = "torchscript";
    impl->meta["module"] = fs::path(jit_file).filename().string();
    impl->meta.erase("weights");
    impl->torch = std::make_unique<JitPart>(std::move(jmod), sys, jit_file);
    return impl;
  }
  // Written by export_torchscript: back to the native model, parameters from the module.
  Json native;
  try {
    native = Json::parse(extra[kNativeModelFile]);
  } catch (const Json::exception& e) {
    fail(jit_file, std::string("malformed ") + kNativeModelFile + ": " + e.what());
  }
  if (native.value("system", std::string()) != system)
    fail(jit_file, "model is for system '" + native.value("system", std::string("?")) +
                       "', asked for '" + system + "'");
  Json arch = require_key(native, "architecture", jit_file);
  Net net = make_net(sys, arch);
  {
    torch::NoGradGuard no_grad;
    for (auto& p : net->named_parameters(true)) {
      const std::string name = ts_name(p.key());
      if (!jmod.hasattr(name))
        fail(jit_file, "TorchScript module has no parameter '" + name + "' of its model");
      const torch::Tensor t = jmod.attr(name).toTensor();
      if (t.sizes() != p.value().sizes())
        fail(jit_file, "parameter '" + name + "' has the wrong shape");
      p.value().copy_(t);
    }
  }
  const double ts = native.value("time_scale", 1.0);
  native["module"] = fs::path(jit_file).filename().string();
  return native_impl(net, sys, std::move(arch), std::move(native), ts, jit_file);
}

std::unique_ptr<NeuralModels::Impl> torch_load(const std::string& path, const std::string& system) {
  set_torch_threads(1);
  const SystemInfo sys = system_info(system);
  if (!fs::is_directory(path)) return load_jit(path, sys, system);
  const std::string mj = (fs::path(path) / "model.json").string();
  Json m = read_json_file(mj);
  if (m.value("backend", std::string()) == "torchscript")
    return load_jit((fs::path(path) / require_key(m, "module", mj).get<std::string>()).string(),
                    sys, system);
  Json arch = require_key(m, "architecture", mj);
  Net net = make_net(sys, arch);
  load_net_checked(net, (fs::path(path) / m.value("weights", std::string("weights.pt"))).string());
  const double ts = m.value("time_scale", 1.0);
  return native_impl(net, sys, std::move(arch), std::move(m), ts, path);
}

const bool kRegistered = [] {
  torch_hooks().load = &torch_load;
  torch_hooks().make_part = &make_net_part;
  return true;
}();

}  // namespace

void enable_libtorch_models() {
  if (!kRegistered) std::abort();  // the reference keeps this file, and so its hooks, linked
}

// ---------------------------------------------------------------- NeuralModels

NeuralModels NeuralModels::create_untrained(const std::string& system, const Json& overrides,
                                            std::uint64_t seed) {
  const SystemInfo sys = system_info(system);
  Json arch = resolve_architecture(system, overrides);
  torch::manual_seed(seed);
  Net net = make_net(sys, arch);
  Json meta = model_metadata(sys, arch);
  return NeuralModels(native_impl(net, sys, std::move(arch), std::move(meta), 1.0,
                                  "untrained " + system + " model"));
}

void NeuralModels::export_torchscript(const std::string& file, double dropout_p,
                                      bool carry_native) const {
  const Impl& I = *impl_;
  if (is_torchscript()) fail(file, "the model is already a TorchScript module");
  if (carry_native && dropout_p >= 0)
    fail(file, "a module that carries the native model keeps the model's own dropout");
  if (I.has_controller && !carry_native)
    fail(file,
         "a TorchScript module has no controller method: export this model with the native "
         "model carried (`mpcmpnet export --format torchscript`, docs/NETWORKS.md)");
  const std::unique_ptr<TorchPart> made = I.torch ? nullptr : make_net_part(I);
  const Net& net = static_cast<const NetPart&>(I.torch ? *I.torch : *made).net;
  torch::jit::Module m("__torch__.mpcmpnet.Model");
  for (const auto& p : net->named_parameters(true))
    m.register_parameter(ts_name(p.key()), p.value().detach().clone(), false);
  const double p = dropout_p >= 0 ? dropout_p : net->gen->dropout_p();
  std::string src;
  src += "def encode(self, voxels: Tensor) -> Tensor:\n";
  src += net->enc_g->torchscript("enc_g_", "voxels", "zg");
  src += net->enc_d->torchscript("enc_d_", "voxels", "zd");
  src += "    return torch.cat([zg, zd], 1)\n\n";
  const std::string zg = std::to_string(net->enc_g->out_dim);
  for (const char* name : {"generate", "generate_mean"}) {
    src += std::string("def ") + name + "(self, z: Tensor, x: Tensor, goal: Tensor) -> Tensor:\n";
    src += "    v = torch.cat([z[:, 0:" + zg + "], x, goal], 1)\n";
    src += net->gen->torchscript("gen_", "v", "y", std::string(name) == "generate" ? p : 0.0);
    if (net->heads > 1) {
      // A head per row: drawn from the logits' softmax, or the most probable one (the mean).
      const std::string k = std::to_string(net->heads), n = std::to_string(net->nx),
                        kn = std::to_string(net->heads * net->nx);
      src += "    l = y[:, " + kn + ":]\n";
      src += std::string(name) == "generate" ? "    h = torch.multinomial(torch.softmax(l, 1), 1)\n"
                                             : "    h = torch.argmax(l, 1, True)\n";
      src += "    y = y[:, 0:" + kn + "].reshape([-1, " + k + ", " + n +
             "]).gather(1, h.unsqueeze(2).expand([-1, 1, " + n + "])).squeeze(1)\n";
    }
    if (net->predict_delta) src += "    y = y + x\n";
    if (net->quat >= 0 && quaternion_after_mlp(net->predict_delta, net->heads)) {
      const std::string a = std::to_string(net->quat), b = std::to_string(net->quat + 4);
      src += "    q = y[:, " + a + ":" + b + "]\n";
      src += "    q = q / torch.clamp_min(torch.norm(q, 2, 1, True), 1e-6)\n";
      src += "    y = torch.cat([y[:, 0:" + a + "], q, y[:, " + b + ":]], 1)\n";
    }
    src += "    return y\n\n";
  }
  std::ostringstream ts;
  ts.precision(17);
  ts << I.time_scale;
  src += "def score(self, z: Tensor, x: Tensor, goal: Tensor) -> Tensor:\n";
  src += "    v = torch.cat([z[:, " + zg + ":], x, goal], 1)\n";
  src += net->disc->torchscript("disc_", "v", "y", 0.0);
  src += "    return y.reshape([-1]) * " + ts.str() + "\n";
  try {
    m.define(src);
    // The native model's description travels with the module: `--model FILE` rebuilds the
    // native model from it and the module's parameters, so it plans exactly as the folder did.
    torch::jit::ExtraFilesMap extra;
    if (carry_native) {
      Json native = I.meta;
      native["architecture"] = I.arch;
      native["time_scale"] = I.time_scale;
      native.erase("backend");
      native.erase("module");
      native.erase("weights");
      extra[kNativeModelFile] = native.dump();
    }
    const std::string tmp = file + ".tmp." + std::to_string(::getpid());
    m.save(tmp, extra);
    fs::rename(tmp, file);
  } catch (const c10::Error& e) {
    fail(file,
         std::string("TorchScript export failed: ") + e.what_without_backtrace() + "\n" + src);
  }
}

}  // namespace mpcmpnet
