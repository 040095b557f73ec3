// mpcmpnet train: the encoder + generator and the discriminator from an expert dataset; and the
// hidden `nn-bench` (inference latency of a model at several batch sizes).
#ifdef MPCMPNET_HAVE_NN
#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "commands.hpp"
#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/core/timer.hpp"
#include "mpcmpnet/data/pairs.hpp"
#include "mpcmpnet/nn/models.hpp"
#include "mpcmpnet/nn/torch.hpp"
#include "mpcmpnet/nn/train.hpp"
#include "mpcmpnet/systems/registry.hpp"

namespace mpcmpnet::cli {

namespace {

std::string joined_args;

Json parse_json_arg(const std::string& text, const std::string& what) {
  if (text.empty()) return Json();
  std::string t = text;
  if (std::filesystem::exists(text)) return read_json_file(text);
  try {
    return Json::parse(t);
  } catch (const std::exception& e) {
    fail(what, std::string("neither a file nor valid JSON: ") + e.what());
  }
}

void register_train(CLI::App& app) {
  auto* c = app.add_subcommand(
      "train", "Train the encoder + generator and the discriminator on an expert dataset");
  static TrainOptions o;
  static std::string arch_text, pairs_text;
  static bool quiet = false;
  c->add_option("--system", o.system, "system")->required();
  c->add_option("--data", o.data_dir, "packed dataset folder (data/<system>)")->required();
  c->add_option("--out", o.out_dir, "model folder to write (models/<system>)")->required();
  add_number(c, "--epochs", o.epochs, "epochs", 0, 1e6)->capture_default_str();
  add_number(c, "--batch", o.batch, "batch size", 1, 1e6)->capture_default_str();
  add_number(c, "--lr", o.lr, "Adam learning rate", 1e-12, 10)->capture_default_str();
  add_number(c, "--lr-step", o.lr_step_epochs, "lr ×0.9 every this many epochs", 1, 1e6)
      ->capture_default_str();
  add_number(c, "--seed", o.seed, "seed (weights, shuffling, dropout, pairs)", 0, 9.2e18)
      ->capture_default_str();
  add_number(c, "--threads", o.threads, "torch intra-op threads", 1, 1024)->capture_default_str();
  c->add_option("--arch", arch_text,
                "architecture overrides: JSON text or file (merged on the defaults)");
  c->add_option("--pairs", pairs_text, "pair options: JSON text or file (docs/NETWORKS.md)");
  add_number(c, "--max-d-steps", o.max_d_steps_per_epoch,
             "cap on discriminator steps per epoch (0 = all)", 0, 1e9);
  c->add_option("--extra-pairs", o.extra_pairs,
                "folder of extra generator pairs from `mpcmpnet dagger` (repeatable)");
  c->add_option("--init-from", o.init_from,
                "model folder whose parameters start the networks, whose architecture --arch "
                "changes and whose time scale D keeps (e.g. models/<system>)");
  c->add_option("--train", o.parts,
                "the networks that train, comma-separated: generator, discriminator, "
                "controller (default: all the architecture has)")
      ->delimiter(',');
  c->add_flag("--fresh", o.fresh, "ignore an existing checkpoint in --out and start over");
  c->add_flag("--quiet", quiet, "no progress bar (one line per epoch)");
  c->callback([] {
    if (!is_known_system(o.system)) fail("--system", "unknown system '" + o.system + "'");
    o.architecture = parse_json_arg(arch_text, "--arch");
    const Json pj = parse_json_arg(pairs_text, "--pairs");
    if (!pj.is_null()) {
      const std::uint64_t seed = o.pairs.seed;
      o.pairs = PairOptions::from_json(pj, "--pairs");
      if (!pj.contains("seed")) o.pairs.seed = seed;
      resolve_pair_options(o.system, o.pairs);  // bad options fail before the data loads
    }
    o.progress = !quiet;
    o.command_line = joined_args;
    const TrainSummary s = train_models(o);
    const Json& b = s.metrics["best"];
    const Json& base = s.metrics["baselines"];
    const Json last = s.metrics["epochs"].empty() ? Json::object() : s.metrics["epochs"].back();
    std::printf("trained %s: %d epochs (%d this run%s) in %.1f s\n", o.system.c_str(),
                s.epochs_done, s.epochs_run, s.resumed ? ", resumed" : "", s.seconds);
    std::printf("  G val %.6f (epoch %d)  baselines: next=current %.6f  next=goal %.6f\n",
                b["g_val"].get<double>(), b["g_epoch"].get<int>(),
                base["g_val_next_equals_current"].get<double>(),
                base["g_val_next_equals_goal"].get<double>());
    std::printf("  D val %.5f (epoch %d)  Spearman %.3f\n", b["d_val"].get<double>(),
                b["d_epoch"].get<int>(), b["d_val_spearman"].get<double>());
    if (b.contains("c_val"))
      std::printf("  C val %.6f (epoch %d)  baseline: the middle of the box %.6f\n",
                  b["c_val"].get<double>(), b["c_epoch"].get<int>(),
                  base["c_val_middle"].get<double>());
    if (last.contains("g_steps_per_s"))
      std::printf("  speed: G %.1f steps/s, D %.1f steps/s (batch %d, %d threads)\n",
                  last["g_steps_per_s"].get<double>(), last["d_steps_per_s"].get<double>(), o.batch,
                  o.threads);
    std::printf("wrote %s/{model.json,%s,metrics.json,loss.svg,checkpoint.pt}\n", o.out_dir.c_str(),
                kWeightsFile);
  });
}

// Hidden: inference latency (median of repeated calls) at several batch sizes.
void register_nn_bench(CLI::App& app) {
  auto* c = app.add_subcommand("nn-bench", "Inference latency of a model (hidden)");
  c->group("");  // hidden from --help
  static std::string system, model;
  static int threads = 1, reps = 200;
  c->add_option("--system", system, "system")->required();
  c->add_option("--model", model,
                "model folder or TorchScript file (default: untrained default architecture)");
  add_number(c, "--threads", threads, "torch threads", 1, 1024)->capture_default_str();
  add_number(c, "--reps", reps, "repetitions per batch size", 1, 1e6)->capture_default_str();
  c->callback([] {
    set_torch_threads(threads);
    NeuralModels m =
        model.empty() ? NeuralModels::create_untrained(system) : NeuralModels::load(model, system);
    const int nx = m.state_dim();
    m.set_world(std::vector<float>(m.voxel_cells(), 0.0f));
    std::vector<double> goal(static_cast<std::size_t>(nx));
    visit_system(system, [&](auto s) {
      const auto rest = decltype(s)::rest_state();
      std::copy(rest.begin(), rest.end(), goal.begin());
    });
    // Both inference paths side by side in one run (libtorch-backend models; TorchScript
    // models only have the libtorch one).
    const bool has_fast = m.fast_inference();
    std::printf("%-6s %-7s %14s %14s %14s %14s\n", "batch", "path", "sample_next", "predict_next",
                "score", "set_world");
    for (int n : {1, 5, 8, 16, 64, 128}) {
      std::vector<double> x(static_cast<std::size_t>(n * nx)), out(x.size()),
          s(static_cast<std::size_t>(n));
      for (int i = 0; i < n; ++i)
        for (int k = 0; k < nx; ++k)
          x[static_cast<std::size_t>(i * nx + k)] = goal[static_cast<std::size_t>(k)];
      auto time = [&](auto&& f) {
        std::vector<double> t;
        for (int r = 0; r < 10; ++r) f(r);
        for (int r = 0; r < reps; ++r) {
          Stopwatch w;
          f(r);
          t.push_back(w.seconds());
        }
        std::sort(t.begin(), t.end());
        return t[t.size() / 2] * 1e6;
      };
      for (const bool fast : {true, false}) {
        if (fast && !has_fast) continue;
        m.set_fast_inference(fast);
        const double a = time([&](int r) {
          m.sample_next(x.data(), n, goal.data(), out.data(), static_cast<std::uint64_t>(r));
        });
        const double b = time([&](int) { m.predict_next(x.data(), n, goal.data(), out.data()); });
        const double d = time([&](int) { m.score(x.data(), n, goal.data(), s.data()); });
        const double w = time([&](int) { m.set_world(std::vector<float>(m.voxel_cells(), 0.0f)); });
        std::printf("%-6d %-7s %11.1f us %11.1f us %11.1f us %11.1f us\n", n,
                    fast ? "fast" : "libtorch", a, b, d, w);
      }
    }
    m.set_fast_inference(has_fast);
  });
}

void register_all_nn(CLI::App& app) {
  enable_libtorch_models();
  register_train(app);
  register_nn_bench(app);
}

const Registrar registrar(110, register_all_nn);

}  // namespace

// Records the command line for metrics.json (set from the process's /proc/self/cmdline).
struct CmdlineRecorder {
  CmdlineRecorder() {
    std::string s;
    try {
      s = read_text_file("/proc/self/cmdline");
    } catch (...) {
    }
    for (char& ch : s)
      if (ch == '\0') ch = ' ';
    while (!s.empty() && s.back() == ' ') s.pop_back();
    joined_args = s;
  }
};
static const CmdlineRecorder cmdline_recorder;

}  // namespace mpcmpnet::cli
#endif
