// The networks' model wrapper without libtorch: architecture defaults, model files, planning
// inference. libtorch's side (training, TorchScript, weights.pt) is src/nn/torch/.
#include "mpcmpnet/nn/models.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "model_impl.hpp"
#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/systems/registry.hpp"
#include "mpcmpnet/world/voxel.hpp"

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
  return merge_architecture(default_architecture(system), overrides);
}

Json merge_architecture(Json a, const Json& overrides) {
  if (!overrides.is_null()) {
    if (!overrides.is_object()) fail("architecture", "must be a JSON object");
    for (auto it = overrides.begin(); it != overrides.end(); ++it)
      if (it.key() != "encoder" && it.key() != "generator" && it.key() != "discriminator" &&
          it.key() != "discriminator_encoder" && it.key() != "controller")
        fail("architecture", "unknown part '" + it.key() +
                                 "' (expected encoder, generator, discriminator, "
                                 "discriminator_encoder, controller)");
    Json rest = overrides;
    rest.erase("controller");
    a.merge_patch(rest);
    // A new controller starts from the (overridden) generator's MLP: one head, no step
    // prediction.
    if (overrides.contains("controller")) {
      if (!a.contains("controller")) {
        Json c = a.at("generator");
        c.erase("predict_delta");
        c.erase("heads");
        a["controller"] = std::move(c);
      }
      a["controller"].merge_patch(overrides.at("controller"));
    }
  }
  return a;
}

// ---------------------------------------------------------------- helpers (model_impl.hpp)

namespace nnimpl {

TorchHooks& torch_hooks() {
  static TorchHooks hooks;
  return hooks;
}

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
    s.channels = s.voxel_shape.size() == 3 ? static_cast<int>(s.voxel_shape[2]) : 1;
    s.height = static_cast<int>(s.voxel_shape[0]);
    s.width = static_cast<int>(s.voxel_shape[1]);
    s.nu = S::kControlDim;
    s.u_lo.assign(S::kControlLo.begin(), S::kControlLo.end());
    s.u_hi.assign(S::kControlHi.begin(), S::kControlHi.end());
    s.dt = S::kDt;
    s.max_steps = S::kSstMaxSteps;
    return s;
  });
}

std::vector<float> voxels_to_chw(const SystemInfo& s, const std::vector<float>& v) {
  if (v.size() != s.cells)
    fail("voxels", "expected " + std::to_string(s.cells) + " cells for " + s.name + ", got " +
                       std::to_string(v.size()));
  if (s.voxel_shape.size() != 3) return v;
  std::vector<float> out(v.size());
  const auto C = static_cast<std::size_t>(s.channels), H = static_cast<std::size_t>(s.height),
             W = static_cast<std::size_t>(s.width);
  for (std::size_t y = 0; y < H; ++y)
    for (std::size_t x = 0; x < W; ++x)
      for (std::size_t c = 0; c < C; ++c) out[(c * H + y) * W + x] = v[(y * W + x) * C + c];
  return out;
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

void normalize_controls(const SystemInfo& s, const double* in, int n, float* out) {
  const int w = s.nu + 1;
  const double t_max = s.max_steps * s.dt;
  for (int r = 0; r < n; ++r) {
    const double* x = in + static_cast<std::size_t>(r) * w;
    float* o = out + static_cast<std::size_t>(r) * w;
    for (int i = 0; i < s.nu; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const double half = 0.5 * (s.u_hi[k] - s.u_lo[k]), mid = 0.5 * (s.u_hi[k] + s.u_lo[k]);
      o[i] = static_cast<float>(half > 0 ? (x[i] - mid) / half : 0.0);
    }
    o[s.nu] = static_cast<float>(2.0 * x[s.nu] / t_max - 1.0);
  }
}

void denormalize_controls(const SystemInfo& s, const float* in, int n, double* u, int* steps) {
  const int w = s.nu + 1;
  for (int r = 0; r < n; ++r) {
    const float* x = in + static_cast<std::size_t>(r) * w;
    for (int i = 0; i < s.nu; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const double v = std::clamp(static_cast<double>(x[i]), -1.0, 1.0);
      const double half = 0.5 * (s.u_hi[k] - s.u_lo[k]), mid = 0.5 * (s.u_hi[k] + s.u_lo[k]);
      u[static_cast<std::size_t>(r) * static_cast<std::size_t>(s.nu) + k] = mid + half * v;
    }
    const double t = std::clamp(static_cast<double>(x[s.nu]), -1.0, 1.0);
    const long k = std::lround(0.5 * (t + 1.0) * s.max_steps);
    steps[r] = static_cast<int>(std::clamp<long>(k, 1, s.max_steps));
  }
}

Json model_metadata(const SystemInfo& s, const Json& arch) {
  Json m;
  m["format"] = kModelFormat;
  m["version"] = 1;
  m["backend"] = "native";
  m["weights"] = kWeightsFile;
  m["system"] = s.name;
  m["state_dim"] = s.nx;
  m["voxel_shape"] = s.voxel_shape;
  m["normalization"] = {
      {"scale", s.scale},
      {"rule",
       "network state = state / scale (angles wrapped; a quaternion with qw >= 0); outputs "
       "× scale then projected"}};
  m["voxel_layout"] = s.voxel_shape.size() == 3
                          ? "[iz][ix][iy] channels (z slices) from the [ix][iy][iz] grid"
                          : "[1][ix][iy] from the [ix][iy] grid";
  m["architecture"] = arch;
  m["time_scale"] = 1.0;
  return m;
}

}  // namespace nnimpl

// ---------------------------------------------------------------- NeuralModels

void NeuralModels::Impl::build_runtime(const std::string& where) {
  try {
    const Json& de = arch.contains("discriminator_encoder") ? arch.at("discriminator_encoder")
                                                            : arch.at("encoder");
    enc_g = InferenceEncoder(arch.at("encoder"), weights, "enc_g.", sys.channels, sys.height,
                             sys.width, where);
    enc_d = InferenceEncoder(de, weights, "enc_d.", sys.channels, sys.height, sys.width, where);
    predict_delta = arch.at("generator").value("predict_delta", false);
    heads = generator_heads(arch.at("generator"));
    gen = build_mlp(arch.at("generator"), weights, "gen.", enc_g.out_dim(), sys.nx, sys.nx,
                    generator_outputs(sys.nx, heads),
                    quaternion_after_mlp(predict_delta, heads) ? -1 : sys.quat, where);
    disc = build_mlp(arch.at("discriminator"), weights, "disc.", enc_d.out_dim(), sys.nx, sys.nx, 1,
                     -1, where);
    has_controller = arch.contains("controller");
    if (has_controller) {
      enc_c = InferenceEncoder(arch.at("encoder"), weights, "enc_c.", sys.channels, sys.height,
                               sys.width, where);
      controller_heads = generator_heads(arch.at("controller"), "controller");
      ctrl = build_mlp(arch.at("controller"), weights, "ctrl.", enc_c.out_dim(), sys.nx, sys.nx,
                       generator_outputs(sys.nu + 1, controller_heads), -1, where);
      ctrl_rows = build_mlp(arch.at("controller"), weights, "ctrl.", enc_c.out_dim(), 2 * sys.nx, 0,
                            generator_outputs(sys.nu + 1, controller_heads), -1, where);
    }
  } catch (const Json::exception& e) {
    fail(where, std::string("malformed architecture (") + e.what() + ")");
  } catch (const std::invalid_argument& e) {
    fail(where, std::string("invalid architecture: ") + e.what());
  }
  runtime_available = use_runtime = true;
}

namespace {

// G on the torch-free networks: the network's output, plus x (predict_delta), quaternion
// renormalised.
void runtime_inputs(NeuralModels::Impl& I, const double* states, int n, const double* goal,
                    const std::vector<float>& z) {
  const auto nx = static_cast<std::size_t>(I.sys.nx);
  I.xs.resize(static_cast<std::size_t>(n) * nx);
  normalize_rows(I.sys, states, n, I.xs.data());
  I.constant.assign(z.begin(), z.end());
  I.constant.resize(z.size() + nx);
  normalize_rows(I.sys, goal, 1, I.constant.data() + z.size());
  I.ys.resize(static_cast<std::size_t>(n) * nx);
}

void generate(NeuralModels::Impl& I, const double* states, int n, const double* goal, double* out,
              const std::uint64_t* seed) {
  if (!I.has_world) fail(I.source, "set_world() must be called before sampling or scoring");
  if (n <= 0) return;
  if (I.use_runtime) {
    runtime_inputs(I, states, n, goal, I.zg);
    Rng rng(seed ? *seed : 0);
    const int nx = I.sys.nx;
    I.ys.resize(static_cast<std::size_t>(n) *
                static_cast<std::size_t>(generator_outputs(nx, I.heads)));
    I.gen.forward(I.xs.data(), n, I.constant.data(), seed ? &rng : nullptr, I.ys.data(), I.scratch);
    select_heads(I.ys.data(), n, nx, I.heads, seed ? &rng : nullptr);
    I.ys.resize(static_cast<std::size_t>(n) * static_cast<std::size_t>(nx));
    if (I.predict_delta)
      for (std::size_t k = 0; k < I.ys.size(); ++k) I.ys[k] += I.xs[k];
    if (quaternion_after_mlp(I.predict_delta, I.heads) && I.sys.quat >= 0)
      normalize_quaternions(I.ys.data(), n, nx, I.sys.quat);
  } else {
    runtime_inputs(I, states, n, goal, {});
    I.torch->generate(I.xs.data(), n, I.constant.data(), seed, I.ys);
  }
  denormalize_rows(I.sys, I.ys.data(), n, out);
}

// C on the torch-free networks (libtorch's part has no controller: a model with one plans with
// fast inference).
// `goals`: one goal for every row (goal_per_row false) or one per row.
void controls(NeuralModels::Impl& I, const double* states, int n, const double* goals,
              bool goal_per_row, double* u, int* steps, const std::uint64_t* seed) {
  if (!I.has_world) fail(I.source, "set_world() must be called before sampling or scoring");
  if (!I.has_controller) fail(I.source, "the model has no controller");
  if (!I.use_runtime)
    fail(I.source, "the controller runs on the torch-free networks only (fast inference on)");
  if (n <= 0) return;
  const auto nx = static_cast<std::size_t>(I.sys.nx);
  if (goal_per_row) {
    // Rows [norm(x) | norm(goal)]; the constant part is the world encoding alone.
    I.xs.resize(static_cast<std::size_t>(n) * 2 * nx);
    for (int r = 0; r < n; ++r) {
      float* dst = I.xs.data() + static_cast<std::size_t>(r) * 2 * nx;
      normalize_rows(I.sys, states + static_cast<std::size_t>(r) * nx, 1, dst);
      normalize_rows(I.sys, goals + static_cast<std::size_t>(r) * nx, 1, dst + nx);
    }
    I.constant.assign(I.zc.begin(), I.zc.end());
  } else {
    runtime_inputs(I, states, n, goals, I.zc);
  }
  Rng rng(seed ? *seed : 0);
  const int w = I.sys.nu + 1;
  I.ys.resize(static_cast<std::size_t>(n) *
              static_cast<std::size_t>(generator_outputs(w, I.controller_heads)));
  (goal_per_row ? I.ctrl_rows : I.ctrl)
      .forward(I.xs.data(), n, I.constant.data(), seed ? &rng : nullptr, I.ys.data(), I.scratch);
  select_heads(I.ys.data(), n, w, I.controller_heads, seed ? &rng : nullptr);
  denormalize_controls(I.sys, I.ys.data(), n, u, steps);
}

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
  } catch (const std::exception& e) {
    fail(where, std::string("model does not fit system ") + m.system() + ": " + e.what());
  }
}

std::unique_ptr<NeuralModels::Impl> torch_load(const std::string& path, const std::string& system,
                                               const std::string& what) {
  if (!torch_hooks().load)
    fail(path, what +
                   ", which only a program linked with libtorch reads (`mpcmpnet-torch`, the "
                   "same commands): convert it once with `mpcmpnet-torch export --format folder "
                   "--model " +
                   path + " --out DIR` (docs/NETWORKS.md, \"Model files\")");
  return torch_hooks().load(path, system);
}

}  // namespace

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
  return impl_->torch && impl_->torch->jit();
}
bool NeuralModels::fast_inference() const {
  return impl_->use_runtime;
}
void NeuralModels::set_fast_inference(bool on) {
  Impl& I = *impl_;
  if (on) {
    I.use_runtime = I.runtime_available;
    return;
  }
  if (!I.torch) {
    if (!torch_hooks().make_part)
      fail(I.source,
           "libtorch's computation of the networks needs a program linked with "
           "mpcmpnet::torch");
    I.torch = torch_hooks().make_part(I);
    if (I.has_world) I.torch->set_world(I.voxels);
  }
  I.use_runtime = false;
}

NeuralModels NeuralModels::load(const std::string& path, const std::string& system) {
  if (!is_known_system(system)) fail(path, "unknown system '" + system + "'");
  std::unique_ptr<Impl> impl;
  if (fs::is_directory(path)) {
    const std::string mj = (fs::path(path) / "model.json").string();
    if (!fs::exists(mj)) fail(path, "no model.json: not a model folder");
    Json m = read_json_file(mj);
    const SystemInfo sys = system_info(system);
    auto need = [&](const char* k) -> const Json& { return require_key(m, k, mj); };
    if (m.value("format", std::string()) != kModelFormat)
      fail(mj, "format is '" + m.value("format", std::string("?")) + "', expected " + kModelFormat);
    const std::string msys = need("system").get<std::string>();
    if (msys != system) fail(mj, "model is for system '" + msys + "', asked for '" + system + "'");
    const int nx = need("state_dim").get<int>();
    if (nx != sys.nx)
      fail(mj, "state_dim " + std::to_string(nx) + " does not match " + system + " (" +
                   std::to_string(sys.nx) + ")");
    const auto vs = need("voxel_shape").get<std::vector<std::size_t>>();
    if (vs != sys.voxel_shape)
      fail(mj, "voxel_shape " + need("voxel_shape").dump() + " does not match " + system + "'s " +
                   Json(sys.voxel_shape).dump());
    if (m.contains("normalization")) {
      const auto sc = m["normalization"].value("scale", std::vector<double>());
      if (sc != sys.scale)
        fail(mj, "normalisation scale " + m["normalization"]["scale"].dump() + " differs from " +
                     system + "'s " + Json(sys.scale).dump());
    }
    std::string backend = m.value("backend", std::string("native"));
    if (backend == "libtorch") backend = "native";  // the name before the weights were torch-free
    const std::string weights = m.value("weights", std::string("weights.pt"));
    if (backend != "native" && backend != "torchscript")
      fail(mj, "unknown backend '" + backend + "' (expected native or torchscript)");
    if (backend == "torchscript") {
      impl = torch_load(path, system, "names a TorchScript module");
    } else if (!weights.ends_with(".safetensors")) {
      impl = torch_load(path, system, "holds libtorch weights (" + weights + ")");
    } else {
      impl = std::make_unique<Impl>();
      impl->sys = sys;
      impl->source = path;
      impl->arch = need("architecture");
      impl->time_scale = m.value("time_scale", 1.0);
      impl->meta = std::move(m);
      const std::string wf = (fs::path(path) / weights).string();
      if (!fs::exists(wf)) fail(wf, "no such file (model.json names it as the weights)");
      impl->weights = read_weights(wf);
      for (const auto& [name, t] : impl->weights)
        for (float v : t.data)
          if (!std::isfinite(v)) fail(wf, "parameter " + name + " is not finite");
      impl->build_runtime(wf);
    }
  } else {
    if (!fs::exists(path)) fail(path, "no such model file or folder");
    impl = torch_load(path, system, "is a TorchScript module");
  }
  NeuralModels m(std::move(impl));
  probe(m, m.impl_->source);
  m.impl_->has_world = false;
  return m;
}

void NeuralModels::set_world(const World& w) {
  set_world(voxelize(w, voxel_spec_for(impl_->sys.name)));
}

void NeuralModels::set_world(const std::vector<float>& voxels) {
  Impl& I = *impl_;
  const std::vector<float> chw = voxels_to_chw(I.sys, voxels);
  if (I.runtime_available) {
    I.zg = I.enc_g.encode(chw);
    I.zd = I.enc_d.encode(chw);
    if (I.has_controller) I.zc = I.enc_c.encode(chw);
  }
  if (I.torch) I.torch->set_world(voxels);
  I.voxels = voxels;
  I.has_world = true;
}

void NeuralModels::sample_next(const double* states, int n, const double* goal, double* out,
                               std::uint64_t seed) {
  generate(*impl_, states, n, goal, out, &seed);
}

void NeuralModels::predict_next(const double* states, int n, const double* goal, double* out) {
  generate(*impl_, states, n, goal, out, nullptr);
}

bool NeuralModels::has_controller() const {
  return impl_->has_controller;
}
int NeuralModels::control_dim() const {
  return impl_->sys.nu;
}

void NeuralModels::sample_controls(const double* states, int n, const double* goal, double* u,
                                   int* steps, std::uint64_t seed) {
  controls(*impl_, states, n, goal, false, u, steps, &seed);
}

void NeuralModels::sample_controls_towards(const double* states, const double* goals, int n,
                                           double* u, int* steps, std::uint64_t seed) {
  controls(*impl_, states, n, goals, true, u, steps, &seed);
}

void NeuralModels::predict_controls(const double* states, int n, const double* goal, double* u,
                                    int* steps) {
  controls(*impl_, states, n, goal, false, u, steps, nullptr);
}

void NeuralModels::score(const double* states, int n, const double* goal, double* out) {
  Impl& I = *impl_;
  if (!I.has_world) fail(I.source, "set_world() must be called before sampling or scoring");
  if (n <= 0) return;
  if (I.use_runtime) {
    runtime_inputs(I, states, n, goal, I.zd);
    I.disc.forward(I.xs.data(), n, I.constant.data(), nullptr, I.ys.data(), I.scratch);
    // libtorch multiplies in float: the same product here
    for (int i = 0; i < n; ++i)
      out[i] = I.ys[static_cast<std::size_t>(i)] * static_cast<float>(I.time_scale);
    return;
  }
  runtime_inputs(I, states, n, goal, {});
  I.torch->score(I.xs.data(), n, I.constant.data(), I.ys);
  for (int i = 0; i < n; ++i) out[i] = I.ys[static_cast<std::size_t>(i)];
}

void NeuralModels::save(const std::string& dir, const Json& extra) const {
  const Impl& I = *impl_;
  if (I.weights.empty()) fail(dir, "a TorchScript model cannot be saved as a model folder");
  fs::create_directories(dir);
  write_weights((fs::path(dir) / kWeightsFile).string(), I.weights);
  Json m = I.meta;
  m["backend"] = "native";
  m["weights"] = kWeightsFile;
  m["architecture"] = I.arch;
  m["time_scale"] = I.time_scale;
  m.erase("module");
  if (extra.is_object()) m.merge_patch(extra);
  write_file_atomic((fs::path(dir) / "model.json").string(), m.dump(1) + "\n");
}

}  // namespace mpcmpnet
