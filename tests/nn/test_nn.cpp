// Networks, model files, TorchScript and a tiny training run (docs/NETWORKS.md).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>

#include "../../src/nn/torch/networks.hpp"
#include "../temp_dir.hpp"
#include "mpcmpnet/core/npy.hpp"
#include "mpcmpnet/core/weights.hpp"
#include "mpcmpnet/data/expert.hpp"
#include "mpcmpnet/nn/dagger.hpp"
#include "mpcmpnet/nn/models.hpp"
#include "mpcmpnet/nn/train.hpp"
#include "mpcmpnet/planners/presets.hpp"
#include "mpcmpnet/propagate/propagate.hpp"
#include "mpcmpnet/steer/settings.hpp"
#include "mpcmpnet/systems/registry.hpp"
#include "mpcmpnet/world/voxel.hpp"

using namespace mpcmpnet;
namespace fs = std::filesystem;

namespace {

const Json kSmall = Json::parse(R"({
  "encoder": {"convs": [{"out": 4, "kernel": 6, "stride": 2}], "fc": [16, 8]},
  "generator": {"type": "mlp", "hidden": [32, 32], "activation": "prelu", "dropout": 0.5, "dropout_layers": [0, 1]},
  "discriminator": {"type": "residual", "hidden": [32, 16], "activation": "leaky_relu"}})");

// Scratch folders live under one directory of this process (ctest runs each test in its own
// process, in parallel), removed when the process ends.
fs::path temp_dir(const std::string& name) {
  static const test_support::TempDir root("mpcmpnet_nn_tests");
  const fs::path d = root.path / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string expect_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no mpcmpnet::Error";
  return "";
}

World car_world() {
  return make_world("car", 8.0, {{15.0, 25.0, 0.0}, {-15.0, -20.0, 0.0}});
}

// A packed car dataset of random valid paths (2 worlds, `n` paths each), in its own folder
// (ctest runs the tests of this file in parallel).
std::string tiny_dataset(int n, const std::string& name = "dataset") {
  const fs::path dir = temp_dir(name);
  fs::create_directories(dir / "worlds");
  const World worlds[2] = {car_world(), make_world("car", 8.0, {{0.0, 0.0, 0.0}})};
  for (int wi = 0; wi < 2; ++wi) {
    char name[64];
    std::snprintf(name, sizeof name, "world_%02d", wi);
    save_world((dir / "worlds" / (std::string(name) + ".json")).string(), worlds[wi]);
    write_npy((dir / "worlds" / (std::string(name) + ".voxels.npy")).string(), {32, 32},
              voxelize(worlds[wi], voxel_spec_for("car")));
  }
  ExpertConfig cfg;
  cfg.system = "car";
  write_file_atomic((dir / "config.json").string(), cfg.to_json().dump());
  Rng r(5);
  for (int wi = 0; wi < 2; ++wi)
    for (int k = 0; k < n; ++k) {
      Car::State x;
      do x = Car::sample_state(r);
      while (!is_valid<Car>(x, worlds[wi]));
      Json states = Json::array(), controls = Json::array(), durations = Json::array();
      states.push_back(x);
      double cost = 0;
      for (int s = 0, tries = 0; s < 5 && tries < 100; ++tries) {
        const Car::Control u{r.uniform(0.5, 2.0), r.uniform(-0.5, 0.5)};
        const int steps = static_cast<int>(r.uniform_int(200, 1000));
        Car::State y = x;
        if (propagate<Car>(y, u, steps, worlds[wi]) != steps) continue;
        x = y;
        states.push_back(x);
        controls.push_back(u);
        durations.push_back(steps * Car::kDt);
        cost += steps * Car::kDt;
        ++s;
      }
      Json rec{{"world", wi},
               {"problem", 1000 + k},
               {"role", "train"},
               {"solved", true},
               {"states", states},
               {"controls", controls},
               {"durations", durations},
               {"cost", cost},
               {"start", states.front()},
               {"goal", states.back()}};
      char name[64];
      std::snprintf(name, sizeof name, "records/train/w%02d/p%05d.json", wi, 1000 + k);
      fs::create_directories((dir / name).parent_path());
      write_file_atomic((dir / name).string(), rec.dump());
    }
  pack_dataset(dir.string());
  return dir.string();
}

// Training of the small networks on a tiny car dataset into a fresh scratch folder `out`.
TrainOptions small_car_training(const std::string& data, const std::string& out) {
  TrainOptions o;
  o.system = "car";
  o.data_dir = data;
  o.out_dir = temp_dir(out).string();
  o.batch = 64;
  o.threads = 1;
  o.architecture = kSmall;
  o.pairs.val_fraction = 0.2;
  o.progress = false;
  return o;
}

}  // namespace

TEST(Networks, DefaultArchitecturesBuildWithSpecShapes) {
  // docs/NETWORKS.md: encoder flatten sizes 343 (car/cart-pole), 256 (acrobot), 4608 (quadrotor).
  for (const char* s : kSystemNames) {
    const nnimpl::SystemInfo si = nnimpl::system_info(s);
    nnimpl::Net net = nnimpl::make_net(si, default_architecture(s));
    const auto params = net->named_parameters(true);
    const auto fc0 = params["enc_g.fc0.weight"].sizes();
    const int flat = std::string(s) == "acrobot" ? 256 : std::string(s) == "quadrotor" ? 4608 : 343;
    EXPECT_EQ(fc0[1], flat) << s;
    torch::NoGradGuard ng;
    torch::Tensor v = torch::zeros({3, si.channels, si.height, si.width});
    torch::Tensor z = net->enc_g->forward(v);
    EXPECT_EQ(z.size(1), std::string(s) == "quadrotor" ? 64 : 32);
    torch::Tensor x = torch::zeros({3, si.nx});
    EXPECT_EQ(net->generate(z, x, x).sizes(), (std::vector<std::int64_t>{3, si.nx}));
    EXPECT_EQ(net->score(net->enc_d->forward(v), x, x).sizes(), (std::vector<std::int64_t>{3}));
  }
  EXPECT_NE(expect_error([] {
              resolve_architecture("car", Json{{"decoder", 1}});
            }).find("decoder"),
            std::string::npos);
}

// The default architecture each system's file states is the one its shipped model was trained
// with (models trained with --arch overrides are skipped).
TEST(Networks, DefaultArchitectureIsTheShippedModels) {
  for (const char* s : kSystemNames) {
    const std::string mj = std::string(MPCMPNET_SOURCE_DIR) + "/models/" + s + "/model.json";
    if (!std::filesystem::exists(mj)) continue;
    const Json m = read_json_file(mj);
    if (m["training"].value("command", std::string()).find("--arch") != std::string::npos) continue;
    EXPECT_EQ(default_architecture(s), m["architecture"]) << s;
  }
}

TEST(Networks, NormalisationRoundTripAndVoxelLayout) {
  for (const char* s : kSystemNames) {
    visit_system(s, [&](auto sys) {
      using S = decltype(sys);
      const nnimpl::SystemInfo si = nnimpl::system_info(s);
      Rng r(3);
      for (int k = 0; k < 20; ++k) {
        typename S::State x = S::sample_state(r);
        float f[S::kStateDim];
        double back[S::kStateDim];
        nnimpl::normalize_rows(si, x.data(), 1, f);
        for (int i = 0; i < S::kStateDim; ++i) EXPECT_LE(std::fabs(f[i]), 1.0f + 1e-6f);
        nnimpl::denormalize_rows(si, f, 1, back);
        double sign = 1;
        if constexpr (requires { S::kQuatOffset; }) sign = x[6] < 0 ? -1 : 1;
        for (int i = 0; i < S::kStateDim; ++i) {
          const double expect = (S::kStateDim == 13 && i >= 3 && i < 7) ? sign * x[i] : x[i];
          EXPECT_NEAR(back[i], expect, 1e-5 * S::kNormScale[i]) << s << " " << i;
        }
      }
    });
  }
  // Quadrotor grid [ix][iy][iz] → channels iz, rows ix, columns iy.
  const nnimpl::SystemInfo q = nnimpl::system_info("quadrotor");
  std::vector<float> v(32 * 32 * 32, 0.0f);
  v[(3 * 32 + 5) * 32 + 7] = 1.0f;  // ix 3, iy 5, iz 7
  const torch::Tensor t = nnimpl::voxels_to_tensor(q, v);
  EXPECT_EQ(t.sizes(), (std::vector<std::int64_t>{32, 32, 32}));
  EXPECT_EQ(t[7][3][5].item<float>(), 1.0f);
  EXPECT_EQ(t.sum().item<float>(), 1.0f);
}

TEST(Models, OutputsAreProjectedAndDropoutVaries) {
  for (const char* s : {"acrobot", "quadrotor"}) {
    NeuralModels m = NeuralModels::create_untrained(s, {}, 2);
    const int nx = m.state_dim();
    EXPECT_NE(expect_error([&] {
                double x[13] = {}, o[13];
                m.score(x, 1, x, o);
              }).find("set_world"),
              std::string::npos);
    m.set_world(std::vector<float>(m.voxel_cells(), 0.0f));
    std::vector<double> x(static_cast<std::size_t>(nx) * 5, 0.3),
        goal(static_cast<std::size_t>(nx), -0.2), a(x.size()), b(x.size()), c(x.size());
    m.sample_next(x.data(), 5, goal.data(), a.data(), 11);
    m.sample_next(x.data(), 5, goal.data(), b.data(), 11);
    m.sample_next(x.data(), 5, goal.data(), c.data(), 12);
    EXPECT_EQ(a, b);  // deterministic given the seed
    EXPECT_NE(a, c);  // dropout: other seeds, other samples
    // Rows of one call differ too (independent masks), although their inputs are identical.
    EXPECT_FALSE(std::equal(a.begin(), a.begin() + nx, a.begin() + nx));
    m.predict_next(x.data(), 5, goal.data(), b.data());
    for (int i = 0; i < nx; ++i) EXPECT_NEAR(b[i], b[nx + i], 1e-6);  // same input, no dropout
    for (int r = 0; r < 5; ++r) {
      const double* y = a.data() + r * nx;
      if (std::string(s) == "quadrotor") {
        EXPECT_NEAR(y[3] * y[3] + y[4] * y[4] + y[5] * y[5] + y[6] * y[6], 1.0, 1e-9);
      } else {
        EXPECT_LE(std::fabs(y[0]), kPi);
        EXPECT_LE(std::fabs(y[1]), kPi);
      }
    }
    std::vector<double> sc(5);
    m.score(x.data(), 5, goal.data(), sc.data());
    EXPECT_NEAR(sc[0], sc[4], 1e-5);  // rows may differ in the last bits (GEMM blocking)
  }
}

// The planners' libtorch-free inference (src/nn/inference.hpp) computes what libtorch does, to
// float rounding, with the same dropout masks for the same seed: every default architecture,
// a residual generator with identity skips, the register-blocked (≤ 16 rows) and the Eigen
// (> 16 rows) kernels.
TEST(Models, FastInferenceEqualsLibtorch) {
  const Json identity_skips = Json::parse(R"({
    "encoder": {"convs": [{"out": 4, "kernel": 6, "stride": 2}], "fc": [16, 8]},
    "generator": {"type": "residual", "hidden": [14, 14], "activation": "prelu", "dropout": 0.3,
                  "dropout_layers": [0, 1]},
    "discriminator": {"type": "residual", "hidden": [14, 7], "activation": "prelu"}})");
  struct Case {
    const char* system;
    Json arch;
  };
  // Several generator heads: the head draw follows the dropout masks on both paths.
  const Json heads = Json::parse(R"({"generator": {"heads": 3}})");
  const Case cases[] = {{"acrobot", {}},     {"cartpole", {}},        {"car", {}},
                        {"quadrotor", {}},   {"car", identity_skips}, {"acrobot", heads},
                        {"quadrotor", heads}};
  for (const Case& c : cases) {
    SCOPED_TRACE(std::string(c.system) + " " + c.arch.dump());
    NeuralModels m = NeuralModels::create_untrained(c.system, c.arch, 3);
    ASSERT_TRUE(m.fast_inference());
    std::vector<float> vox(m.voxel_cells(), 0.0f);
    for (std::size_t i = 0; i < vox.size(); i += 5) vox[i] = 1.0f;
    m.set_world(vox);
    visit_system(c.system, [&](auto sys) {
      using S = decltype(sys);
      Rng rng(7);
      const typename S::State goal = S::sample_state(rng);
      for (int n : {1, 5, 8, 17, 40}) {
        SCOPED_TRACE("rows " + std::to_string(n));
        std::vector<double> x;
        for (int r = 0; r < n; ++r) {
          const typename S::State s = S::sample_state(rng);
          x.insert(x.end(), s.begin(), s.end());
        }
        std::vector<double> fast(x.size()), slow(x.size()), fs(n), ss(n);
        auto compare = [&](const std::vector<double>& a, const std::vector<double>& b) {
          for (std::size_t k = 0; k < a.size(); ++k)  // angles may wrap at ±π
            EXPECT_NEAR(std::remainder(a[k] - b[k], 2 * kPi), 0.0, 2e-4 * (1 + std::fabs(a[k])))
                << k;
        };
        for (int mode = 0; mode < 3; ++mode) {
          for (bool on : {true, false}) {
            m.set_fast_inference(on);
            std::vector<double>& out = on ? fast : slow;
            std::vector<double>& sc = on ? fs : ss;
            if (mode == 0) m.sample_next(x.data(), n, goal.data(), out.data(), 42);
            if (mode == 1) m.predict_next(x.data(), n, goal.data(), out.data());
            if (mode == 2) m.score(x.data(), n, goal.data(), sc.data());
          }
          if (mode < 2)
            compare(fast, slow);
          else
            compare(fs, ss);
        }
        // The sampled rows are not the mean: dropout was on in both.
        m.set_fast_inference(true);
        std::vector<double> mean(x.size());
        m.predict_next(x.data(), n, goal.data(), mean.data());
        m.sample_next(x.data(), n, goal.data(), fast.data(), 42);
        EXPECT_NE(mean, fast);
      }
    });
  }
  // TorchScript models have only the libtorch path.
  const fs::path dir = temp_dir("fast_jit");
  NeuralModels m = NeuralModels::create_untrained("car", kSmall, 6);
  m.export_torchscript((dir / "model.ts").string());
  NeuralModels j = NeuralModels::load((dir / "model.ts").string(), "car");
  j.set_fast_inference(true);
  EXPECT_FALSE(j.fast_inference());
}

TEST(Models, SaveLoadIdenticalAndBadFilesRefused) {
  const fs::path dir = temp_dir("model");
  NeuralModels m = NeuralModels::create_untrained("car", kSmall, 4);
  m.save(dir.string());
  NeuralModels l = NeuralModels::load(dir.string(), "car");
  const World w = car_world();
  m.set_world(w);
  l.set_world(w);
  const double x[6] = {1, 2, 0.5, -3, 4, -2}, g[3] = {10, -20, 1};
  double a[6], b[6], sa[2], sb[2];
  m.predict_next(x, 2, g, a);
  l.predict_next(x, 2, g, b);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(a[i], b[i]);
  m.sample_next(x, 2, g, a, 9);
  l.sample_next(x, 2, g, b, 9);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(a[i], b[i]);
  m.score(x, 2, g, sa);
  l.score(x, 2, g, sb);
  EXPECT_EQ(sa[0], sb[0]);
  EXPECT_EQ(sa[1], sb[1]);

  // Wrong system.
  EXPECT_NE(expect_error([&] {
              NeuralModels::load(dir.string(), "acrobot");
            }).find("model is for system 'car'"),
            std::string::npos);
  // Architecture in model.json that does not match the weights.
  const std::string mj = (dir / "model.json").string();
  const std::string good = read_text_file(mj);
  Json j = Json::parse(good);
  j["architecture"]["generator"]["hidden"] = {32, 16};
  write_file_atomic(mj, j.dump());
  const std::string e1 = expect_error([&] { NeuralModels::load(dir.string(), "car"); });
  EXPECT_NE(e1.find(kWeightsFile), std::string::npos) << e1;
  EXPECT_NE(e1.find("gen."), std::string::npos) << e1;
  // Mismatched state dimension.
  j = Json::parse(good);
  j["state_dim"] = 4;
  write_file_atomic(mj, j.dump());
  EXPECT_NE(expect_error([&] { NeuralModels::load(dir.string(), "car"); }).find("state_dim 4"),
            std::string::npos);
  // Corrupt weights and corrupt JSON.
  write_file_atomic(mj, good);
  write_file_atomic((dir / kWeightsFile).string(), "not a weights file");
  EXPECT_NE(expect_error([&] { NeuralModels::load(dir.string(), "car"); }).find(kWeightsFile),
            std::string::npos);
  write_file_atomic(mj, "{ truncated");
  EXPECT_NE(expect_error([&] { NeuralModels::load(dir.string(), "car"); }).find("model.json"),
            std::string::npos);
  EXPECT_NE(
      expect_error([&] { NeuralModels::load((dir / "missing").string(), "car"); }).find("missing"),
      std::string::npos);
}

// A model folder of libtorch's weights.pt (as models were saved before the weights were
// torch-free) loads with mpcmpnet::torch, plans as the same networks saved torch-free, and
// converts (`export --format folder`) to a folder with the safetensors weights.
TEST(Models, LibtorchWeightsFolderLoadsAndConverts) {
  using namespace mpcmpnet::nnimpl;
  const SystemInfo sys = system_info("acrobot");
  const Json arch = resolve_architecture("acrobot", kSmall);
  torch::manual_seed(8);
  Net net = make_net(sys, arch);
  const fs::path legacy = temp_dir("legacy_pt"), native = temp_dir("legacy_native");
  torch::save(net, (legacy / "weights.pt").string());
  Json meta = model_metadata(sys, arch);
  meta["backend"] = "libtorch";
  meta["weights"] = "weights.pt";
  write_file_atomic((legacy / "model.json").string(), meta.dump());
  meta["backend"] = "native";
  meta["weights"] = kWeightsFile;
  write_file_atomic((native / "model.json").string(), meta.dump());
  save_net_atomic(net, (native / kWeightsFile).string());

  NeuralModels l = NeuralModels::load(legacy.string(), "acrobot");
  NeuralModels n = NeuralModels::load(native.string(), "acrobot");
  EXPECT_TRUE(l.fast_inference());
  const fs::path converted = temp_dir("legacy_converted");
  l.save(converted.string());
  NeuralModels c = NeuralModels::load(converted.string(), "acrobot");
  EXPECT_EQ(read_json_file((converted / "model.json").string())["weights"], kWeightsFile);
  std::vector<float> vox(l.voxel_cells(), 0.0f);
  for (std::size_t i = 0; i < vox.size(); i += 3) vox[i] = 1.0f;
  const double x[4] = {0.3, -0.2, 1, 2}, g[4] = {3, 0.5, 0, 0};
  double ref[4];
  for (NeuralModels* m : {&l, &n, &c}) {
    m->set_world(vox);
    double y[4];
    m->sample_next(x, 1, g, y, 5);
    if (m == &l) std::copy(y, y + 4, ref);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(y[i], ref[i]);
  }
}

TEST(Models, TorchScriptModuleMadeInCppPlansLikeTheOriginal) {
  const fs::path dir = temp_dir("jit");
  NeuralModels m = NeuralModels::create_untrained("acrobot", kSmall, 6);
  m.export_torchscript((dir / "model.ts").string());
  m.export_torchscript((dir / "mean.ts").string(), 0.0);
  NeuralModels j = NeuralModels::load((dir / "model.ts").string(), "acrobot");
  NeuralModels jm = NeuralModels::load((dir / "mean.ts").string(), "acrobot");
  EXPECT_TRUE(j.is_torchscript());
  std::vector<float> vox(m.voxel_cells(), 0.0f);
  for (std::size_t i = 0; i < vox.size(); i += 7) vox[i] = 0.5f;
  for (auto* n : {&m, &j, &jm}) n->set_world(vox);
  const double x[8] = {0.1, -0.2, 1, 2, 3, 2, -1, -4}, g[4] = {3, 0.5, 0, 0};
  double a[8], b[8], c[8], sa[2], sb[2];
  m.predict_next(x, 2, g, a);
  jm.sample_next(x, 2, g, b, 1);  // dropout 0: the mean
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(a[i], b[i], 1e-5);
  j.predict_next(x, 2, g, c);  // generate_mean
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(a[i], c[i], 1e-5);
  m.score(x, 2, g, sa);
  j.score(x, 2, g, sb);
  EXPECT_NEAR(sa[0], sb[0], 1e-5);
  EXPECT_NEAR(sa[1], sb[1], 1e-5);
  j.sample_next(x, 2, g, b, 1);
  j.sample_next(x, 2, g, c, 1);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(b[i], c[i]);  // torch's generator seeded per call
  j.sample_next(x, 2, g, c, 2);
  EXPECT_FALSE(std::equal(b, b + 8, c));
  // A TorchScript module for another system is refused at load time.
  const std::string e =
      expect_error([&] { NeuralModels::load((dir / "model.ts").string(), "car"); });
  EXPECT_NE(e.find("does not fit system car"), std::string::npos) << e;
  write_file_atomic((dir / "bad.ts").string(), "junk");
  EXPECT_NE(expect_error([&] {
              NeuralModels::load((dir / "bad.ts").string(), "acrobot");
            }).find("bad.ts"),
            std::string::npos);
}

// A generator with several heads: each row takes one head's step (drawn from the logits when
// sampling, the most probable when not); TorchScript modules pick heads the same way; a bad
// head count is refused naming it; training reports the winning and the most probable head.
TEST(Models, GeneratorHeadsPickOneHypothesisPerRow) {
  Json arch = kSmall;
  arch["generator"]["heads"] = 4;
  arch["generator"]["dropout"] = 0.0;
  NeuralModels m = NeuralModels::create_untrained("acrobot", arch, 5);
  std::vector<float> vox(m.voxel_cells(), 0.0f);
  for (std::size_t i = 0; i < vox.size(); i += 7) vox[i] = 0.5f;
  m.set_world(vox);
  const int n = 64;
  std::vector<double> x(4 * n), g = {3, 0.5, 0, 0}, a(4 * n), b(4 * n);
  Rng rng(3);
  for (double& v : x) v = rng.uniform(-1, 1);
  // Dropout is off, so the samples differ from the mean only through the heads drawn; with 64
  // rows some row takes another head than the most probable.
  m.predict_next(x.data(), n, g.data(), a.data());
  m.sample_next(x.data(), n, g.data(), b.data(), 9);
  int differ = 0;
  for (int r = 0; r < n; ++r)
    differ += !std::equal(a.begin() + 4 * r, a.begin() + 4 * r + 4, b.begin() + 4 * r);
  EXPECT_GT(differ, 0);
  EXPECT_LT(differ, n);
  std::vector<double> again(4 * n);
  m.sample_next(x.data(), n, g.data(), again.data(), 9);
  EXPECT_EQ(b, again);  // deterministic in the seed

  const fs::path dir = temp_dir("heads_jit");
  m.export_torchscript((dir / "model.ts").string());
  NeuralModels j = NeuralModels::load((dir / "model.ts").string(), "acrobot");
  j.set_world(vox);
  std::vector<double> c(4 * n);
  j.predict_next(x.data(), n, g.data(), c.data());
  for (int i = 0; i < 4 * n; ++i) EXPECT_NEAR(a[i], c[i], 1e-5);

  arch["generator"]["heads"] = 0;
  EXPECT_NE(expect_error([&] {
              NeuralModels::create_untrained("acrobot", arch, 5);
            }).find("generator.heads"),
            std::string::npos);

  TrainOptions o;
  o.system = "car";
  o.data_dir = tiny_dataset(15);
  o.out_dir = temp_dir("heads_trained").string();
  o.epochs = 3;
  o.batch = 64;
  o.lr = 3e-3;
  o.threads = 1;
  o.architecture = kSmall;
  o.architecture["generator"]["heads"] = 3;
  o.pairs.val_fraction = 0.2;
  o.progress = false;
  const Json metrics = train_models(o).metrics;
  EXPECT_LT(metrics["best"]["g_val"].get<double>(), metrics["initial"]["g_val"].get<double>());
  for (const Json& e : metrics["epochs"])  // the winning head is never worse than the top one
    EXPECT_LE(e["g_val"].get<double>(), e["g_val_top_head"].get<double>() + 1e-9);
  EXPECT_EQ(NeuralModels::load(o.out_dir, "car").metadata()["architecture"]["generator"]["heads"],
            3);
}

// A controller (architecture part "controller"): trained beside G and D, resumed, saved and
// loaded with its weights; its samples are deterministic in the seed and within the bounds; a
// model without one says so; libtorch's path and a bare TorchScript export refuse it clearly.
TEST(Models, ControllerTrainsResumesAndRoundTrips) {
  TrainOptions o = small_car_training(tiny_dataset(15, "controller_dataset"), "controller_trained");
  o.epochs = 3;
  o.lr = 3e-3;
  o.architecture["controller"] = {{"heads", 2}};
  const Json metrics = train_models(o).metrics;
  EXPECT_LT(metrics["best"]["c_val"].get<double>(), metrics["initial"]["c_val"].get<double>());
  EXPECT_GT(metrics["baselines"]["c_val_middle"].get<double>(), 0.0);
  EXPECT_EQ(metrics["epochs"].size(), 3u);
  EXPECT_TRUE(metrics["epochs"][0].contains("c_val"));
  o.epochs = 4;  // the controller's optimiser resumes from the checkpoint too
  const TrainSummary r = train_models(o);
  EXPECT_TRUE(r.resumed);
  EXPECT_EQ(r.epochs_done, 4);

  NeuralModels m = NeuralModels::load(o.out_dir, "car");
  ASSERT_TRUE(m.has_controller());
  EXPECT_EQ(m.metadata()["architecture"]["controller"]["heads"], 2);
  // The controller's MLP starts from the generator's, without its step prediction.
  EXPECT_EQ(m.metadata()["architecture"]["controller"]["hidden"], kSmall["generator"]["hidden"]);
  EXPECT_FALSE(m.metadata()["architecture"]["controller"].contains("predict_delta"));
  m.set_world(car_world());
  const int n = 32;
  std::vector<double> x(3 * n), g = {10, 10, 0};
  Rng rng(2);
  for (int i = 0; i < n; ++i) {
    x[3 * i] = rng.uniform(-20, 20);
    x[3 * i + 1] = rng.uniform(-20, 20);
    x[3 * i + 2] = rng.uniform(-3, 3);
  }
  std::vector<double> u(2 * n), u2(2 * n), um(2 * n);
  std::vector<int> k(n), k2(n), km(n);
  m.sample_controls(x.data(), n, g.data(), u.data(), k.data(), 4);
  m.sample_controls(x.data(), n, g.data(), u2.data(), k2.data(), 4);
  EXPECT_EQ(u, u2);
  EXPECT_EQ(k, k2);
  for (int i = 0; i < n; ++i) {
    EXPECT_GE(u[2 * i], Car::kControlLo[0]);
    EXPECT_LE(u[2 * i], Car::kControlHi[0]);
    EXPECT_GE(u[2 * i + 1], Car::kControlLo[1]);
    EXPECT_LE(u[2 * i + 1], Car::kControlHi[1]);
    EXPECT_GE(k[i], 1);
    EXPECT_LE(k[i], Car::kSstMaxSteps);
  }
  m.predict_controls(x.data(), n, g.data(), um.data(), km.data());
  // A goal per row, all the same goal: the same controls (to float rounding of the first layer).
  {
    std::vector<double> goals(3 * n), ut(2 * n);
    std::vector<int> kt(n);
    for (int i = 0; i < n; ++i) std::copy(g.begin(), g.end(), goals.begin() + 3 * i);
    m.sample_controls_towards(x.data(), goals.data(), n, ut.data(), kt.data(), 4);
    for (int i = 0; i < 2 * n; ++i) EXPECT_NEAR(ut[i], u[i], 1e-4);
    for (int i = 0; i < n; ++i) EXPECT_LE(std::abs(kt[i] - k[i]), 1);
  }

  // Saved and loaded: the same controller.
  const fs::path copy = temp_dir("controller_copy");
  m.save(copy.string());
  NeuralModels c = NeuralModels::load(copy.string(), "car");
  c.set_world(car_world());
  std::vector<double> uc(2 * n);
  std::vector<int> kc(n);
  c.predict_controls(x.data(), n, g.data(), uc.data(), kc.data());
  EXPECT_EQ(uc, um);
  EXPECT_EQ(kc, km);

  // A TorchScript module carries the controller only with the native model.
  const fs::path ts = temp_dir("controller_ts");
  EXPECT_NE(
      expect_error([&] { m.export_torchscript((ts / "bare.ts").string()); }).find("controller"),
      std::string::npos);
  m.export_torchscript((ts / "carried.ts").string(), -1, true);
  NeuralModels j = NeuralModels::load((ts / "carried.ts").string(), "car");
  ASSERT_TRUE(j.has_controller());
  j.set_world(car_world());
  j.predict_controls(x.data(), n, g.data(), uc.data(), kc.data());
  EXPECT_EQ(uc, um);
  EXPECT_EQ(kc, km);

  m.set_fast_inference(false);
  EXPECT_NE(expect_error([&] {
              m.predict_controls(x.data(), n, g.data(), uc.data(), kc.data());
            }).find("fast inference"),
            std::string::npos);
  NeuralModels plain = NeuralModels::create_untrained("car", kSmall, 1);
  plain.set_world(car_world());
  EXPECT_FALSE(plain.has_controller());
  EXPECT_NE(expect_error([&] {
              plain.predict_controls(x.data(), n, g.data(), uc.data(), kc.data());
            }).find("no controller"),
            std::string::npos);
  Json bad = kSmall;
  bad["controller"] = {{"heads", 40}};
  EXPECT_NE(
      expect_error([&] { NeuralModels::create_untrained("car", bad, 1); }).find("controller.heads"),
      std::string::npos);
}

// --init-from with --train controller: a controller added to a trained model trains alone;
// G's and D's parameters and D's time scale stay the model's.
TEST(Training, InitFromTrainsOnlyTheNamedNetworks) {
  TrainOptions o = small_car_training(tiny_dataset(10, "init_dataset"), "init_base");
  o.epochs = 1;
  train_models(o);
  TrainOptions c = o;
  c.init_from = o.out_dir;
  c.out_dir = temp_dir("init_controller").string();
  c.architecture = {{"controller", {{"hidden", {16}}}}};
  c.parts = {"controller"};
  c.epochs = 2;
  const Json m = train_models(c).metrics;
  EXPECT_LT(m["best"]["c_val"].get<double>(), m["initial"]["c_val"].get<double>());
  const Weights a = read_weights((fs::path(o.out_dir) / kWeightsFile).string());
  const Weights b = read_weights((fs::path(c.out_dir) / kWeightsFile).string());
  int same = 0;
  for (const auto& [name, t] : a) {
    ASSERT_TRUE(b.count(name)) << name;
    EXPECT_EQ(b.at(name).data, t.data) << name;
    ++same;
  }
  EXPECT_GT(same, 0);
  EXPECT_TRUE(b.count("ctrl.out.weight"));
  NeuralModels base = NeuralModels::load(o.out_dir, "car"),
               with = NeuralModels::load(c.out_dir, "car");
  EXPECT_EQ(with.metadata()["time_scale"], base.metadata()["time_scale"]);
  EXPECT_EQ(with.metadata()["architecture"]["generator"],
            base.metadata()["architecture"]["generator"]);
  EXPECT_EQ(with.metadata()["init_from"]["dir"], o.out_dir);
  EXPECT_TRUE(with.has_controller());

  TrainOptions bad = o;
  bad.out_dir = temp_dir("init_bad").string();
  bad.parts = {"controller"};
  EXPECT_NE(expect_error([&] { train_models(bad); }).find("--train"), std::string::npos);
  bad.parts = {"critic"};
  EXPECT_NE(expect_error([&] { train_models(bad); }).find("critic"), std::string::npos);
  bad.parts.clear();
  bad.init_from = temp_dir("init_missing").string();
  EXPECT_NE(expect_error([&] { train_models(bad); }).find("--init-from"), std::string::npos);
}

TEST(Training, TinyRunLowersLossAndResumes) {
  const std::string data = tiny_dataset(15);
  const fs::path out = temp_dir("trained");
  TrainOptions o;
  o.system = "car";
  o.data_dir = data;
  o.out_dir = out.string();
  o.epochs = 4;
  o.batch = 64;
  o.lr = 3e-3;
  o.threads = 2;
  o.architecture = kSmall;
  o.pairs.val_fraction = 0.2;
  o.progress = false;
  const TrainSummary s = train_models(o);
  EXPECT_EQ(s.epochs_done, 4);
  const Json& m = s.metrics;
  EXPECT_LT(m["best"]["g_val"].get<double>(), m["initial"]["g_val"].get<double>());
  EXPECT_LT(m["best"]["d_val"].get<double>(), m["initial"]["d_val"].get<double>());
  EXPECT_LT(m["epochs"].back()["g_train"].get<double>(),
            m["epochs"].front()["g_train"].get<double>());
  EXPECT_GT(m["baselines"]["g_val_next_equals_current"].get<double>(), 0.0);
  for (const char* f : {"model.json", kWeightsFile, "metrics.json", "loss.svg", "checkpoint.pt"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  EXPECT_NE(read_text_file((out / "loss.svg").string()).find("<polyline"), std::string::npos);
  NeuralModels model = NeuralModels::load(out.string(), "car");
  EXPECT_EQ(model.metadata()["dataset"]["hash"].get<std::string>().size(), 16u);

  // Resume: two more epochs continue from the checkpoint.
  o.epochs = 6;
  const TrainSummary r = train_models(o);
  EXPECT_TRUE(r.resumed);
  EXPECT_EQ(r.epochs_run, 2);
  EXPECT_EQ(r.epochs_done, 6);
  EXPECT_EQ(r.metrics["epochs"][0], m["epochs"][0]);
  // Different settings: refused with a clear message.
  o.batch = 32;
  EXPECT_NE(expect_error([&] { train_models(o); }).find("--fresh"), std::string::npos);
}

// DAgger's pairs: chains from the training paths outside the validation split, each state they
// reach labelled with a generator waypoint of its own path; deterministic, shardable, written
// and read back, refused when unfinished or for another system; training takes them.
TEST(Dagger, ChainStatesAreLabelledWithTheirPathsWaypoints) {
  const std::string data = tiny_dataset(8, "dagger_dataset");
  const ExpertDataset d = load_expert_dataset(data);
  NeuralModels m = NeuralModels::create_untrained("car", kSmall);
  PairOptions po;
  po.val_fraction = 0.2;
  po.penalty_time = 1;
  po = resolve_pair_options("car", po);
  const CemSettings cem = cem_defaults<Car>(SteerMode::Tree);
  DaggerOptions o;
  o.chains_per_path = 2;
  o.label = DaggerLabel::kNextWaypoint;
  const DaggerResult r = aggregate_generator_pairs(d, m, po, cem, o);
  int eligible = 0;
  // By world: the generator waypoints of its training paths, and every state of those paths.
  std::map<int, std::vector<std::vector<double>>> waypoints, states;
  for (const ExpertPath& p : d.paths) {
    if (p.test || is_validation_path(p.world, p.problem, po)) continue;
    ++eligible;
    const GeneratorTrack t = generator_track("car", p, d.worlds.at(p.world), po);
    for (std::size_t w : t.waypoints)
      waypoints[p.world].emplace_back(t.dense.begin() + w * 3, t.dense.begin() + w * 3 + 3);
    for (std::size_t i = 0; i < t.dense.size(); i += 3)
      states[p.world].emplace_back(t.dense.begin() + i, t.dense.begin() + i + 3);
  }
  ASSERT_GT(eligible, 0);
  EXPECT_EQ(r.paths, eligible);
  EXPECT_EQ(r.chains, 2 * eligible);
  ASSERT_GT(r.pairs.generator_size(), 0u);
  EXPECT_LE(r.pairs.generator_size(), static_cast<std::size_t>(r.links));
  const auto target_of = [](const DaggerResult& x, std::size_t k) {
    return std::vector<double>(x.pairs.g_target.begin() + k * 3,
                               x.pairs.g_target.begin() + k * 3 + 3);
  };
  for (std::size_t k = 0; k < r.pairs.generator_size(); ++k) {
    const auto& ws = waypoints[r.pairs.g_world[k]];
    EXPECT_NE(std::find(ws.begin(), ws.end(), target_of(r, k)), ws.end()) << "pair " << k;
  }
  // Look-ahead labels: states of the same paths, the same chains.
  DaggerOptions ahead = o;
  ahead.label = DaggerLabel::kLookahead;
  const DaggerResult la = aggregate_generator_pairs(d, m, po, cem, ahead);
  EXPECT_EQ(la.pairs.g_state, r.pairs.g_state);
  for (std::size_t k = 0; k < la.pairs.generator_size(); ++k) {
    const auto& xs = states[la.pairs.g_world[k]];
    EXPECT_NE(std::find(xs.begin(), xs.end(), target_of(la, k)), xs.end()) << "pair " << k;
  }
  const DaggerResult again = aggregate_generator_pairs(d, m, po, cem, o);
  EXPECT_EQ(again.pairs.g_state, r.pairs.g_state);
  DaggerOptions half = o;
  half.shards = 2;
  std::size_t sharded = 0;
  for (int k = 0; k < 2; ++k) {
    half.shard = k;
    sharded += aggregate_generator_pairs(d, m, po, cem, half).pairs.generator_size();
  }
  EXPECT_EQ(sharded, r.pairs.generator_size());
  DaggerOptions far = o;
  far.max_offset = 0;  // every reached state is off its path: no labels
  const DaggerResult none = aggregate_generator_pairs(d, m, po, cem, far);
  EXPECT_EQ(none.pairs.generator_size() + none.far, r.pairs.generator_size() + r.far);

  const fs::path dir = temp_dir("dagger_pairs");
  write_generator_pairs(
      dir.string(), "car", r,
      Json{{"model", "untrained"}, {"split", {{"val_fraction", 0.2}, {"seed", 1}}}});
  Json meta;
  const PairSet back = read_generator_pairs(dir.string(), "car", &meta);
  EXPECT_EQ(back.g_target, r.pairs.g_target);
  EXPECT_EQ(back.g_world, r.pairs.g_world);
  EXPECT_EQ(meta["counts"]["pairs"].get<std::size_t>(), r.pairs.generator_size());
  EXPECT_NE(expect_error([&] { read_generator_pairs(dir.string(), "acrobot"); }).find("for 'car'"),
            std::string::npos);

  TrainOptions t;
  t.system = "car";
  t.data_dir = data;
  t.out_dir = temp_dir("dagger_trained").string();
  t.epochs = 1;
  t.batch = 64;
  t.architecture = kSmall;
  t.pairs.val_fraction = 0.2;
  t.progress = false;
  t.extra_pairs = {dir.string()};
  train_models(t);
  const Json model = read_json_file(t.out_dir + "/model.json");
  ASSERT_TRUE(model.contains("extra_pairs"));
  EXPECT_EQ(model["extra_pairs"][0]["pairs"].get<std::size_t>(), r.pairs.generator_size());
  t.pairs.val_fraction = 0.3;  // another split: the chains may have run from its validation paths
  t.fresh = true;
  EXPECT_NE(expect_error([&] { train_models(t); }).find("another validation split"),
            std::string::npos);

  fs::remove(dir / "dagger.json");
  EXPECT_NE(expect_error([&] { read_generator_pairs(dir.string(), "car"); }).find("dagger.json"),
            std::string::npos);
}

TEST(Training, Spearman) {
  EXPECT_NEAR(spearman({1, 2, 3, 4}, {10, 20, 30, 40}), 1.0, 1e-12);
  EXPECT_NEAR(spearman({1, 2, 3, 4}, {4, 3, 2, 1}), -1.0, 1e-12);
  EXPECT_NEAR(spearman({1, 2, 2, 3}, {1, 2, 2, 3}), 1.0, 1e-12);
}
