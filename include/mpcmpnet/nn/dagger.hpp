#pragma once
// Dataset aggregation for the generator (DAgger: S. Ross, G. Gordon, J. A. Bagnell, "A
// reduction of imitation learning and structured prediction to no-regret online learning",
// AISTATS 2011). G is trained on the expert's own states, but the planners ask it about the
// states its earlier proposals led to. Here the planners' learned link — G proposes a target,
// CEM steers towards it — is chained from the start of training paths towards their goals, and
// every state a chain reaches is labelled by the expert path it drifted from, from the path's
// point nearest to it (S::distance): the state one generator interval further along the path
// (the stored node after it for raw-node pairs), as G's own pairs are one interval apart. The pairs
// go to training next to the dataset's (`mpcmpnet train --extra-pairs DIR`). docs/NETWORKS.md,
// "Aggregation".
#include <cstdint>
#include <string>

#include "mpcmpnet/core/io.hpp"
#include "mpcmpnet/data/pairs.hpp"
#include "mpcmpnet/nn/models.hpp"
#include "mpcmpnet/steer/settings.hpp"

namespace mpcmpnet {

// How a reached state's target is chosen from the nearest point of its path.
enum class DaggerLabel {
  kLookahead,     // the path's state one generator interval later (raw nodes: the next node)
  kNextWaypoint,  // the next of the pairs' fixed waypoints (up to one interval: shorter steps)
};

struct DaggerOptions {
  DaggerLabel label = DaggerLabel::kLookahead;
  int paths = 0;            // at most this many training paths (0 = all)
  int chains_per_path = 1;  // chains from each start (each its own random stream)
  int chain_factor = 3;     // a chain takes at most chain_factor × the path's segments + 10 links
  double max_offset = -1;   // no label for a state farther than this from its path (< 0: keep all)
  double goal_bias = 0;     // probability that a link's target is the goal itself (as the planners)
  int shard = 0, shards = 1;  // this process takes every shards-th path from shard
  std::uint64_t seed = 1;
};

struct DaggerResult {
  PairSet pairs;  // generator pairs only (g_*)
  int paths = 0, chains = 0, links = 0, reached_goal = 0, stuck = 0, far = 0;
  double median_offset = 0;  // S::distance of the labelled states from their paths
  Json summary() const;
};

// The pair options `models` was trained with (model.json), else the system's defaults,
// resolved; for the generator's pairs only (penalty samples off, no goal augmentation).
PairOptions trained_generator_pair_options(const NeuralModels& models, const std::string& system,
                                           const std::string& where);

// Chains on the training-role paths outside the validation split of `pairs` (the model's pair
// options, resolved), with `cem` as the steering settings.
DaggerResult aggregate_generator_pairs(const ExpertDataset& d, NeuralModels& models,
                                       const PairOptions& pairs, const CemSettings& cem,
                                       const DaggerOptions& o);

// Writes dir/{g_state,g_goal,g_target,g_world}.npy and dir/dagger.json (`meta` merged into the
// summary); read_generator_pairs reads them back, checking shapes and the system.
void write_generator_pairs(const std::string& dir, const std::string& system, const DaggerResult& r,
                           const Json& meta);
PairSet read_generator_pairs(const std::string& dir, const std::string& system,
                             Json* meta = nullptr);

}  // namespace mpcmpnet
