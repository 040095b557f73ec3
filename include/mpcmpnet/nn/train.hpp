#pragma once
// `mpcmpnet train`: encoder + G end to end (MSE on normalised states, angle differences
// wrapped), a second encoder + D (smooth-L1 on scaled time-to-go, goal augmentation and
// penalty samples) and, with an architecture part "controller", a third encoder + C (MSE on
// the expert's normalised control and hold time); split by path, validation every epoch, best
// weights kept, resumable (checkpoint each epoch, atomically), fixed seeds. Torch-free header.
#include <cstdint>
#include <string>

#include "mpcmpnet/core/io.hpp"
#include "mpcmpnet/data/pairs.hpp"

namespace mpcmpnet {

struct TrainOptions {
  std::string system, data_dir, out_dir;
  int epochs = 30;
  int batch = 256;
  double lr = 1e-3;  // Adam; ×0.9 every `lr_step_epochs` epochs
  int lr_step_epochs = 100;
  std::uint64_t seed = 1;
  int threads = 1;    // 1 measured 7× faster than 2 on our 2-core machines (batch-256 ops are too
                      // small to split)
  Json architecture;  // overrides of default_architecture(system)
  PairOptions pairs;
  // Folders of extra generator pairs (`mpcmpnet dagger`), added to the training pairs.
  std::vector<std::string> extra_pairs;
  int max_d_steps_per_epoch = 0;  // 0 = one pass over the D pairs
  bool progress = true;
  bool fresh = false;        // ignore an existing checkpoint
  std::string command_line;  // recorded in metrics.json / model.json
  // A model folder whose parameters start the networks (those of the same name and shape; the
  // rest start from the seed), whose architecture is the base --arch applies to, and whose
  // time_scale D keeps: a controller added to a shipped model trains alone with
  // parts = {"controller"} and leaves G and D as they were.
  std::string init_from;
  // The networks that train: any of "generator", "discriminator", "controller" (empty: all the
  // architecture has). The others keep their starting parameters.
  std::vector<std::string> parts;
};

struct TrainSummary {
  int epochs_done = 0, epochs_run = 0;
  bool resumed = false;
  double seconds = 0;
  Json metrics;
};

TrainSummary train_models(const TrainOptions& o);

// A simple SVG line plot of the per-epoch losses in `metrics` (metrics.json layout).
std::string loss_curve_svg(const Json& metrics);
// Spearman rank correlation (average ranks for ties).
double spearman(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace mpcmpnet
