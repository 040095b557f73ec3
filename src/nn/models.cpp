// The networks' model wrapper: architecture defaults, model files, TorchScript, inference.
#include "mpcmpnet/nn/models.hpp"

#include <dlfcn.h>
#include <torch/script.h>

#include <filesystem>
#include <sstream>

#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/systems/registry.hpp"
#include "mpcmpnet/world/voxel.hpp"
#include "networks.hpp"

namespace mpcmpnet {

namespace fs = std::filesystem;
using namespace nnimpl;

// ---------------------------------------------------------------- architecture

Json default_architecture(const std::string& system) {
  if (!is_known_system(system)) fail("", "unknown system '" + system + "'");
  // Every system's discriminator and a generator that predicts a step from the current state;
  // the system's file states its encoder and generator on top.
  Json a = {
      {"generator", {{"predict_delta", true}}},
      {"discriminator",
       {{"type", "residual"}, {"hidden", {512, 256, 128, 32}}, {"activation", "leaky_relu"}}}};
  a.merge_patch(
      visit_system(system, [](auto s) { return Json::parse(decltype(s)::kNetworkArchitecture); }));
  return a;
}

Json resolve_architecture(const std::string& system, const Json& overrides) {
  Json a = default_architecture(system);
  if (!overrides.is_null()) {
    if (!overrides.is_object()) fail("architecture", "must be a JSON object");
    for (auto it = overrides.begin(); it != overrides.end(); ++it)
      if (it.key() != "encoder" && it.key() != "generator" && it.key() != "discriminator" &&
          it.key() != "discriminator_encoder")
        fail("architecture",
             "unknown part '" + it.key() +
                 "' (expected encoder, generator, discriminator, discriminator_encoder)");
    a.merge_patch(overrides);
  }
  return a;
}

void set_torch_threads(int n) {
  if (n > 0) at::set_num_threads(n);
  using Fn = void (*)(int);
  if (auto f = reinterpret_cast<Fn>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) f(1);
}

// ---------------------------------------------------------------- helpers (networks.hpp)

namespace nnimpl {

SystemInfo system_info(const std::string& system) {
  return visit_system(system, [&](auto sys) {
    using S = decltype(sys);
    SystemInfo s;
    s.name = S::kName;
    s.nx = S::kStateDim;
    for (int i = 0; i < S::kStateDim; ++i) {
      s.scale.push_back(S::kNormScale[i]);
      s.angle.push_back(S::kIsAngle[i]);
    }
    if constexpr (requires { S::kQuatOffset; }) s.quat = S::kQuatOffset;
    s.voxel_shape = voxel_shape(voxel_spec_for(system));
    s.cells = 1;
    for (auto v : s.voxel_shape) s.cells *= v;
    if (s.voxel_shape.size() == 3) {
      s.channels = static_cast<int>(s.voxel_shape[2]);
      s.height = static_cast<int>(s.voxel_shape[0]);
      s.width = static_cast<int>(s.voxel_shape[1]);
    } else {
      s.channels = 1;
      s.height = static_cast<int>(s.voxel_shape[0]);
      s.width = static_cast<int>(s.voxel_shape[1]);
    }
    return s;
  });
}

torch::Tensor voxels_to_tensor(const SystemInfo& s, const std::vector<float>& v) {
  if (v.size() != s.cells)
    fail("voxels", "expected " + std::to_string(s.cells) + " cells for " + s.name + ", got " +
                       std::to_string(v.size()));
  torch::Tensor t =
      torch::from_blob(const_cast<float*>(v.data()), {static_cast<long>(v.size())}, torch::kFloat32)
          .clone();
  if (s.voxel_shape.size() == 3)
    return t.view({s.height, s.width, s.channels}).permute({2, 0, 1}).contiguous();
  return t.view({1, s.height, s.width});
}

Net make_net(const SystemInfo& s, const Json& arch) {
  try {
    return Net(arch, s.nx, s.channels, s.height, s.width, s.quat);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    fail("architecture", std::string("invalid: ") + e.what());
  }
}

void normalize_rows(const SystemInfo& s, const double* in, int n, float* out) {
  for (int r = 0; r < n; ++r) {
    const double* x = in + static_cast<std::size_t>(r) * s.nx;
    float* o = out + static_cast<std::size_t>(r) * s.nx;
    const double sign = (s.quat >= 0 && x[s.quat + 3] < 0) ? -1.0 : 1.0;
    for (int i = 0; i < s.nx; ++i) {
      double v = x[i];
      if (s.quat >= 0 && i >= s.quat && i < s.quat + 4) v *= sign;
      if (s.angle[static_cast<std::size_t>(i)]) v = wrap_angle(v);
      o[i] = static_cast<float>(v / s.scale[static_cast<std::size_t>(i)]);
    }
  }
}

void denormalize_rows(const SystemInfo& s, const float* in, int n, double* out) {
  visit_system(s.name, [&](auto sys) {
    using S = decltype(sys);
    for (int r = 0; r < n; ++r) {
      const typename S::State x =
          denormalize_state<S>(in + static_cast<std::size_t>(r) * S::kStateDim);
      std::copy(x.begin(), x.end(), out + static_cast<std::size_t>(r) * S::kStateDim);
    }
  });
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

void save_net_atomic(const Net& net, const std::string& path) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  try {
    torch::save(net, tmp);
  } catch (const c10::Error& e) {
    fail(path, std::string("cannot write: ") + e.what_without_backtrace());
  }
  fs::rename(tmp, path);
}

void load_net_checked(Net& net, const std::string& path) {
  if (!fs::exists(path)) fail(path, "no such file");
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
    const auto got = p.value().sizes().vec();
    if (got != expected[p.key()]) {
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

// ---------------------------------------------------------------- NeuralModels

// The extra file of an exported TorchScript module that describes the native model.
constexpr const char* kNativeModelFile = "mpcmpnet_model.json";

struct NeuralModels::Impl {
  SystemInfo sys;
  Json meta, arch;
  double time_scale = 1.0;
  bool jit = false;
  Net net{nullptr};
  torch::jit::Module jmod;
  torch::Tensor zg, zd, zj;  // cached world encodings [1, ·]
  bool has_world = false;
  std::string source;
  // libtorch-free inference (inference.hpp): built once when the weights are in place, on by
  // default for libtorch-backend models.
  bool fast_available = false, fast = false;
  InferenceMlp gen_fast, disc_fast;
  InferenceMlp::Scratch scratch;
  std::vector<float> zg_host, zd_host, xs, constant, ys;

  void build_fast() {
    if (jit || !net->gen->has_hidden_layers() || !net->disc->has_hidden_layers()) return;
    gen_fast = net->gen->to_inference(net->enc_g->out_dim, sys.nx, sys.nx);
    disc_fast = net->disc->to_inference(net->enc_d->out_dim, sys.nx, sys.nx);
    fast_available = fast = true;
  }
  // Normalised rows into xs and the constant input part [z | goal] into `constant`.
  void fast_inputs(const double* states, int n, const double* goal, const std::vector<float>& z) {
    const auto nx = static_cast<std::size_t>(sys.nx);
    xs.resize(static_cast<std::size_t>(n) * nx);
    normalize_rows(sys, states, n, xs.data());
    constant.assign(z.begin(), z.end());
    constant.resize(z.size() + nx);
    normalize_rows(sys, goal, 1, constant.data() + z.size());
    ys.resize(static_cast<std::size_t>(n) * nx);
  }
  // G on the fast path: the network's output, plus x (predict_delta), quaternion renormalised.
  void fast_generate(const double* states, int n, const double* goal, double* out, Rng* rng) {
    fast_inputs(states, n, goal, zg_host);
    gen_fast.forward(xs.data(), n, constant.data(), rng, ys.data(), scratch);
    if (net->predict_delta) {
      for (std::size_t k = 0; k < ys.size(); ++k) ys[k] += xs[k];
      if (sys.quat >= 0) normalize_quaternions(ys.data(), n, sys.nx, sys.quat);
    }
    denormalize_rows(sys, ys.data(), n, out);
  }

  void require_world() const {
    if (!has_world) fail(source, "set_world() must be called before sampling or scoring");
  }
  torch::Tensor rows(const double* states, int n) const {
    torch::Tensor t = torch::empty({n, sys.nx}, torch::kFloat32);
    normalize_rows(sys, states, n, t.data_ptr<float>());
    return t;
  }
  torch::Tensor goal_rows(const double* goal, int n) const {
    return rows(goal, 1).expand({n, sys.nx});
  }
};

NeuralModels::NeuralModels(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
NeuralModels::NeuralModels(NeuralModels&&) noexcept = default;
NeuralModels& NeuralModels::operator=(NeuralModels&&) noexcept = default;
NeuralModels::~NeuralModels() = default;

const std::string& NeuralModels::system() const {
  return impl_->sys.name;
}
int NeuralModels::state_dim() const {
  return impl_->sys.nx;
}
std::size_t NeuralModels::voxel_cells() const {
  return impl_->sys.cells;
}
const Json& NeuralModels::metadata() const {
  return impl_->meta;
}
bool NeuralModels::is_torchscript() const {
  return impl_->jit;
}
bool NeuralModels::fast_inference() const {
  return impl_->fast;
}
void NeuralModels::set_fast_inference(bool on) {
  impl_->fast = on && impl_->fast_available;
}

Json nnimpl::model_metadata(const SystemInfo& s, const Json& arch) {
  Json m;
  m["format"] = kModelFormat;
  m["version"] = 1;
  m["backend"] = "libtorch";
  m["weights"] = "weights.pt";
  m["system"] = s.name;
  m["state_dim"] = s.nx;
  m["voxel_shape"] = s.voxel_shape;
  m["normalization"] = {
      {"scale", s.scale},
      {"rule",
       "network state = state / scale (angles wrapped; quadrotor qw >= 0); outputs "
       "× scale then projected"}};
  m["voxel_layout"] = s.voxel_shape.size() == 3
                          ? "[iz][ix][iy] channels (z slices) from the [ix][iy][iz] grid"
                          : "[1][ix][iy] from the [ix][iy] grid";
  m["architecture"] = arch;
  m["time_scale"] = 1.0;
  return m;
}

namespace {

// Runs the model once on an empty world and a zero state: catches shape mismatches of
// TorchScript modules at load time with a clear message.
void probe(NeuralModels& m, const std::string& where) {
  const int nx = m.state_dim();
  std::vector<double> x(static_cast<std::size_t>(nx) * 2, 0.0),
      out(static_cast<std::size_t>(nx) * 2);
  visit_system(m.system(), [&](auto s) {
    const auto rest = decltype(s)::rest_state();
    for (int i = 0; i < nx; ++i) x[i] = x[nx + i] = rest[i];
  });
  std::vector<double> s(2);
  try {
    m.set_world(std::vector<float>(m.voxel_cells(), 0.0f));
    m.predict_next(x.data(), 2, x.data(), out.data());
    m.score(x.data(), 2, x.data(), s.data());
  } catch (const Error& e) {
    fail(where, std::string("model does not fit system ") + m.system() + ": " + e.what());
  } catch (const std::exception& e) {
    fail(where, std::string("model does not fit system ") + m.system() + ": " + e.what());
  }
}

}  // namespace

NeuralModels NeuralModels::create_untrained(const std::string& system, const Json& overrides,
                                            std::uint64_t seed) {
  auto impl = std::make_unique<Impl>();
  impl->sys = system_info(system);
  impl->arch = resolve_architecture(system, overrides);
  torch::manual_seed(seed);
  impl->net = make_net(impl->sys, impl->arch);
  impl->net->eval();
  impl->meta = model_metadata(impl->sys, impl->arch);
  impl->source = "untrained " + system + " model";
  impl->build_fast();
  return NeuralModels(std::move(impl));
}

NeuralModels NeuralModels::load(const std::string& path, const std::string& system) {
  if (!is_known_system(system)) fail(path, "unknown system '" + system + "'");
  auto impl = std::make_unique<Impl>();
  impl->sys = system_info(system);
  impl->source = path;
  std::string jit_file;
  if (fs::is_directory(path)) {
    const std::string mj = (fs::path(path) / "model.json").string();
    if (!fs::exists(mj)) fail(path, "no model.json: not a model folder");
    impl->meta = read_json_file(mj);
    const Json& m = impl->meta;
    auto need = [&](const char* k) -> const Json& { return require_key(m, k, mj); };
    if (m.value("format", std::string()) != kModelFormat)
      fail(mj, "format is '" + m.value("format", std::string("?")) + "', expected " + kModelFormat);
    const std::string msys = need("system").get<std::string>();
    if (msys != system) fail(mj, "model is for system '" + msys + "', asked for '" + system + "'");
    const int nx = need("state_dim").get<int>();
    if (nx != impl->sys.nx)
      fail(mj, "state_dim " + std::to_string(nx) + " does not match " + system + " (" +
                   std::to_string(impl->sys.nx) + ")");
    const auto vs = need("voxel_shape").get<std::vector<std::size_t>>();
    if (vs != impl->sys.voxel_shape)
      fail(mj, "voxel_shape " + need("voxel_shape").dump() + " does not match " + system + "'s " +
                   Json(impl->sys.voxel_shape).dump());
    if (m.contains("normalization")) {
      const auto sc = m["normalization"].value("scale", std::vector<double>());
      if (sc != impl->sys.scale)
        fail(mj, "normalisation scale " + m["normalization"]["scale"].dump() + " differs from " +
                     system + "'s " + Json(impl->sys.scale).dump());
    }
    impl->time_scale = m.value("time_scale", 1.0);
    const std::string backend = m.value("backend", std::string("libtorch"));
    if (backend == "torchscript") {
      jit_file = (fs::path(path) / need("module").get<std::string>()).string();
    } else if (backend == "libtorch") {
      impl->arch = need("architecture");
      impl->net = make_net(impl->sys, impl->arch);
      load_net_checked(impl->net,
                       (fs::path(path) / m.value("weights", std::string("weights.pt"))).string());
      impl->net->eval();
      impl->build_fast();
    } else {
      fail(mj, "unknown backend '" + backend + "' (expected libtorch or torchscript)");
    }
  } else {
    if (!fs::exists(path)) fail(path, "no such model file or folder");
    jit_file = path;
    impl->meta = model_metadata(impl->sys, Json());
    impl->meta["backend"] = "torchscript";
    impl->meta["module"] = fs::path(path).filename().string();
    impl->meta.erase("weights");
  }
  if (!jit_file.empty()) {
    impl->jit = true;
    torch::jit::ExtraFilesMap extra{{kNativeModelFile, ""}};
    try {
      impl->jmod = torch::jit::load(jit_file, c10::nullopt, extra);
    } catch (const std::exception& e) {
      std::string what = e.what();
      if (what.size() > 300) what = what.substr(0, 300) + "…";
      fail(jit_file, "not a loadable TorchScript module (" + what + ")");
    }
    for (const char* meth : {"encode", "generate", "score"})
      if (!impl->jmod.find_method(meth))
        fail(jit_file, std::string("TorchScript module has no method '") + meth +
                           "' (needs encode(voxels), generate(z, x, goal), score(z, x, goal))");
    impl->jmod.eval();
    if (!extra[kNativeModelFile].empty()) {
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
      impl->arch = require_key(native, "architecture", jit_file);
      impl->time_scale = native.value("time_scale", 1.0);
      impl->net = make_net(impl->sys, impl->arch);
      torch::NoGradGuard no_grad;
      for (auto& p : impl->net->named_parameters(true)) {
        const std::string name = ts_name(p.key());
        if (!impl->jmod.hasattr(name))
          fail(jit_file, "TorchScript module has no parameter '" + name + "' of its model");
        const torch::Tensor t = impl->jmod.attr(name).toTensor();
        if (t.sizes() != p.value().sizes())
          fail(jit_file, "parameter '" + name + "' has the wrong shape");
        p.value().copy_(t);
      }
      impl->net->eval();
      impl->meta = native;
      impl->meta["module"] = fs::path(jit_file).filename().string();
      impl->jit = false;
      impl->jmod = torch::jit::Module();
      impl->build_fast();
      jit_file.clear();
    }
  }
  NeuralModels m(std::move(impl));
  probe(m, jit_file.empty() ? path : jit_file);
  m.impl_->has_world = false;
  return m;
}

void NeuralModels::set_world(const World& w) {
  set_world(voxelize(w, voxel_spec_for(impl_->sys.name)));
}

void NeuralModels::set_world(const std::vector<float>& voxels) {
  Impl& I = *impl_;
  c10::InferenceMode guard;
  torch::Tensor v = voxels_to_tensor(I.sys, voxels).unsqueeze(0);
  if (I.jit) {
    I.zj = I.jmod.get_method("encode")({v}).toTensor();
  } else {
    I.zg = I.net->enc_g->forward(v);
    I.zd = I.net->enc_d->forward(v);
    auto host = [](const torch::Tensor& z) {
      const torch::Tensor c = z.to(torch::kFloat32).contiguous();
      return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
    };
    I.zg_host = host(I.zg);
    I.zd_host = host(I.zd);
  }
  I.has_world = true;
}

namespace {
void write_rows(const NeuralModels::Impl& I, torch::Tensor y, int n, double* out,
                const std::string& where) {
  y = y.to(torch::kFloat32).contiguous();
  if (y.dim() != 2 || y.size(0) != n || y.size(1) != I.sys.nx) {
    std::ostringstream os;
    os << "generator output has shape " << y.sizes() << ", expected [" << n << ", " << I.sys.nx
       << "]";
    fail(where, os.str());
  }
  denormalize_rows(I.sys, y.data_ptr<float>(), n, out);
}
torch::Tensor expand_z(const torch::Tensor& z, int n) {
  std::vector<std::int64_t> sz = z.sizes().vec();
  sz[0] = n;
  return z.expand(sz);
}
}  // namespace

void NeuralModels::sample_next(const double* states, int n, const double* goal, double* out,
                               std::uint64_t seed) {
  Impl& I = *impl_;
  I.require_world();
  if (n <= 0) return;
  if (I.fast) {
    Rng rng(seed);
    I.fast_generate(states, n, goal, out, &rng);
    return;
  }
  c10::InferenceMode guard;
  torch::Tensor x = I.rows(states, n), g = I.goal_rows(goal, n);
  torch::Tensor y;
  if (I.jit) {
    torch::manual_seed(seed);  // the module's own dropout draws from torch's generator
    y = I.jmod.get_method("generate")({expand_z(I.zj, n), x, g}).toTensor();
  } else {
    Rng rng(seed);
    y = I.net->generate(I.zg.expand({n, I.zg.size(1)}), x, g, DropMode::kMask, &rng);
  }
  write_rows(I, y, n, out, I.source);
}

void NeuralModels::predict_next(const double* states, int n, const double* goal, double* out) {
  Impl& I = *impl_;
  I.require_world();
  if (n <= 0) return;
  if (I.fast) {
    I.fast_generate(states, n, goal, out, nullptr);
    return;
  }
  c10::InferenceMode guard;
  torch::Tensor x = I.rows(states, n), g = I.goal_rows(goal, n);
  torch::Tensor y;
  if (I.jit) {
    // TorchScript modules sample with their own dropout; the "mean" is the module's eval output
    // when it defines generate_mean, otherwise a fixed-seed sample.
    if (I.jmod.find_method("generate_mean"))
      y = I.jmod.get_method("generate_mean")({expand_z(I.zj, n), x, g}).toTensor();
    else {
      torch::manual_seed(0);
      y = I.jmod.get_method("generate")({expand_z(I.zj, n), x, g}).toTensor();
    }
  } else {
    y = I.net->generate(I.zg.expand({n, I.zg.size(1)}), x, g, DropMode::kOff);
  }
  write_rows(I, y, n, out, I.source);
}

void NeuralModels::score(const double* states, int n, const double* goal, double* out) {
  Impl& I = *impl_;
  I.require_world();
  if (n <= 0) return;
  if (I.fast) {
    I.fast_inputs(states, n, goal, I.zd_host);
    I.disc_fast.forward(I.xs.data(), n, I.constant.data(), nullptr, I.ys.data(), I.scratch);
    // torch multiplies in float: the same product here
    for (int i = 0; i < n; ++i)
      out[i] = I.ys[static_cast<std::size_t>(i)] * static_cast<float>(I.time_scale);
    return;
  }
  c10::InferenceMode guard;
  torch::Tensor x = I.rows(states, n), g = I.goal_rows(goal, n);
  torch::Tensor y;
  if (I.jit)
    y = I.jmod.get_method("score")({expand_z(I.zj, n), x, g}).toTensor();
  else
    y = I.net->score(I.zd.expand({n, I.zd.size(1)}), x, g) * I.time_scale;
  y = y.to(torch::kFloat32).reshape({-1}).contiguous();
  if (y.size(0) != n)
    fail(I.source, "discriminator output has " + std::to_string(y.size(0)) + " values, expected " +
                       std::to_string(n));
  const float* d = y.data_ptr<float>();
  for (int i = 0; i < n; ++i) out[i] = d[i];
}

void NeuralModels::save(const std::string& dir, const Json& extra) const {
  const Impl& I = *impl_;
  if (I.jit) fail(dir, "a TorchScript model cannot be saved as libtorch weights");
  fs::create_directories(dir);
  save_net_atomic(I.net, (fs::path(dir) / "weights.pt").string());
  Json m = I.meta;
  if (extra.is_object()) m.merge_patch(extra);
  write_file_atomic((fs::path(dir) / "model.json").string(), m.dump(1) + "\n");
}

void NeuralModels::export_torchscript(const std::string& file, double dropout_p,
                                      bool carry_native) const {
  const Impl& I = *impl_;
  if (I.jit) fail(file, "the model is already a TorchScript module");
  if (carry_native && dropout_p >= 0)
    fail(file, "a module that carries the native model keeps the model's own dropout");
  torch::jit::Module m("__torch__.mpcmpnet.Model");
  for (const auto& p : I.net->named_parameters(true))
    m.register_parameter(ts_name(p.key()), p.value().detach().clone(), false);
  const double p = dropout_p >= 0 ? dropout_p : I.net->gen->dropout_p();
  std::string src;
  src += "def encode(self, voxels: Tensor) -> Tensor:\n";
  src += I.net->enc_g->torchscript("enc_g_", "voxels", "zg");
  src += I.net->enc_d->torchscript("enc_d_", "voxels", "zd");
  src += "    return torch.cat([zg, zd], 1)\n\n";
  const std::string zg = std::to_string(I.net->enc_g->out_dim);
  for (const char* name : {"generate", "generate_mean"}) {
    src += std::string("def ") + name + "(self, z: Tensor, x: Tensor, goal: Tensor) -> Tensor:\n";
    src += "    v = torch.cat([z[:, 0:" + zg + "], x, goal], 1)\n";
    src += I.net->gen->torchscript("gen_", "v", "y", std::string(name) == "generate" ? p : 0.0);
    if (I.net->predict_delta) {
      src += "    y = y + x\n";
      if (I.net->quat >= 0) {
        const std::string a = std::to_string(I.net->quat), b = std::to_string(I.net->quat + 4);
        src += "    q = y[:, " + a + ":" + b + "]\n";
        src += "    q = q / torch.clamp_min(torch.norm(q, 2, 1, True), 1e-6)\n";
        src += "    y = torch.cat([y[:, 0:" + a + "], q, y[:, " + b + ":]], 1)\n";
      }
    }
    src += "    return y\n\n";
  }
  std::ostringstream ts;
  ts.precision(17);
  ts << I.time_scale;
  src += "def score(self, z: Tensor, x: Tensor, goal: Tensor) -> Tensor:\n";
  src += "    v = torch.cat([z[:, " + zg + ":], x, goal], 1)\n";
  src += I.net->disc->torchscript("disc_", "v", "y", 0.0);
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
