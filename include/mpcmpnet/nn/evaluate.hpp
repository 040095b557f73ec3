#pragma once
// Where a trained model helps and where it fails, on expert paths (docs/NETWORKS.md,
// "Diagnosing a model"). The planners' learned stages chain "G proposes a target, CEM steers
// towards it"; this measures the two links separately and the chain as a whole:
//   1. generator: distance of G's sample from the expert's next state, against "next = current";
//   2. steering: how close CEM gets to G's target, and to the expert's next state, from the
//      expert's states;
//   3. discriminator: D's time-to-go from the path's states (every discriminator interval)
//      against the expert's remaining time: rank correlation and relative error;
//   4. chains from the start without a tree (nn/chain.hpp): G alone (no dynamics, what G
//      learned) and G + CEM (what stage 1 does along one branch); with a controller, chains of
//      its rollouts too.
#include <cstdint>
#include <string>

#include "mpcmpnet/data/pairs.hpp"
#include "mpcmpnet/nn/models.hpp"
#include "mpcmpnet/steer/settings.hpp"

namespace mpcmpnet {

struct EvaluateOptions {
  std::string role = "test";     // "test" or "train" paths
  bool validation_only = false;  // train role: only the validation split of `pairs`
  int paths = 50;                // at most this many
  int chain_factor = 3;  // a chain may take chain_factor × the expert's segments + 10 links
  double goal_bias = 0;  // the planner's: a link's target is the goal with this probability
  std::uint64_t seed = 1;
};

struct ModelEvaluation {
  int paths = 0, generator_pairs = 0;
  double generator_interval = 0;
  // Generator (medians of S::distance).
  double g_error = 0, stay_error = 0, g_step = 0, g_invalid_percent = 0;
  // Steering: remaining / initial distance, median and the share ≤ 0.25 (%).
  double to_g = 0, to_g_within = 0, to_next = 0, to_next_within = 0;
  // Discriminator on the paths' states (the D pairs of kind "path"): Spearman against the
  // expert's time-to-go, the median of |D − t| / t (t > 0), and the mean of D(start) / cost.
  int d_states = 0;
  double d_spearman = 0, d_relative_error = 0, d_start_ratio = 0;
  // Chains from the start.
  int g_alone_reached = 0, reached = 0, stuck = 0, stuck_no_motion = 0, stuck_no_progress = 0;
  double mean_closest = 0, cost_ratio = 0, stuck_link = 0;
  // A model with a controller: chains of its rollouts from the start (nn/chain.hpp), one
  // sample per link (what C learned), and D's pick of `controller_samples` per link (MP-Path's
  // learned stage along one branch).
  bool controller = false;
  int c_reached = 0, cd_reached = 0, controller_samples = 5;
  double c_mean_closest = 0, cd_mean_closest = 0, cd_cost_ratio = 0;
  double seconds = 0;
};

// Fails naming the flag for options no evaluation can run with (before any data loads).
void check_evaluate_options(const EvaluateOptions& o);

// `pairs`: the pair options the model was trained with (trained_generator_pair_options), so
// "the expert's next state" is what G was trained to predict. Fails when no path qualifies.
ModelEvaluation evaluate_model(const ExpertDataset& d, NeuralModels& models,
                               const PairOptions& pairs, const CemSettings& cem,
                               const EvaluateOptions& o);

}  // namespace mpcmpnet
