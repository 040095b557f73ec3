#pragma once
// Training pairs from stored expert paths (docs/NETWORKS.md, "Training pairs"), torch-free.
//
// Generator pairs: (x_k, goal) → x_{k+1}, goal = the last state of the path. With a re-sampling
// interval Δ > 0 every segment is re-propagated densely (propagate<S>) and a state kept every Δ
// seconds (plus the final state); Δ = 0 uses the raw path nodes.
// Discriminator pairs: (x_i, goal) → time-to-go (s), states every Δ_D seconds along the dense
// path; goal augmentation: every later kept waypoint x_j is also a goal, label t_j − t_i (at
// most `goals_per_state` random ones per state, plus the final goal always).
// Penalty samples (label = penalty_time): in-collision states sampled in the path's world, and
// "unreachable" pairs: a random valid state far (S::distance > far_distance) from the goal.
// A quaternion (S::kQuatOffset) has its sign made canonical (qw ≥ 0) everywhere.
// Split by path: a path is held out for validation iff hash(seed, world, problem) falls below
// val_fraction — deterministic, independent of the order and of the other paths.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "mpcmpnet/world/world.hpp"

namespace mpcmpnet {

struct ExpertPath {
  int world = 0, problem = 0;
  bool test = false;              // role "test" (benchmark problems: never used for training)
  std::vector<double> states;     // (segments + 1) × state_dim, start first
  std::vector<double> controls;   // segments × control_dim
  std::vector<double> durations;  // segments
  double cost = 0;
  int segments() const { return static_cast<int>(durations.size()); }
};

struct ExpertDataset {
  std::string system, dir;
  int state_dim = 0, control_dim = 0;
  std::vector<ExpertPath> paths;
  std::map<int, World> worlds;               // by world id
  std::map<int, std::vector<float>> voxels;  // by world id, layout of world/voxel.hpp
  std::vector<std::size_t> voxel_shape;
  std::uint64_t hash = 0;  // FNV-1a 64 over arrays/*.npy (sorted by name) — see docs/NETWORKS.md
  std::string hash_hex() const;
};

// Reads dir/manifest.json, dir/arrays/*.npy and dir/worlds/world_XX.{json,voxels.npy} (voxels
// are rasterised when the .npy is missing). Errors name the file.
ExpertDataset load_expert_dataset(const std::string& dir);
// FNV-1a 64 of the concatenated contents of the given files (in the given order).
std::uint64_t fnv1a64_files(const std::vector<std::string>& files);

struct PairOptions {
  double generator_interval = -1;      // s; < 0: the system's kGeneratorPairInterval (0 = raw)
  double discriminator_interval = -1;  // s; < 0: the system's kDiscriminatorPairInterval
  int goals_per_state = 8;             // augmented goals per D state (0 = all later waypoints)
  // Augmented goals per G state (0 = none): the same pair (state → next state) with a later
  // waypoint of the path as the goal. Training paths only: validation pairs stay unaugmented,
  // so G's validation loss is comparable across settings.
  int generator_goals_per_state = 0;
  // The controller's goals: false, the path's goal (and augmented later waypoints): C learns
  // the expert's policy. true (hindsight): the state its control reaches, the stored node at
  // the end of the expert's segment, plus `controller_random_per_state` random controls and
  // durations from each waypoint labelled with where they end: C learns a steer.
  bool controller_hindsight = false;
  int controller_random_per_state = 0;
  int collision_samples_per_path = 2;
  int unreachable_samples_per_path = 1;
  double penalty_time = -1;  // s; < 0: 2 × the largest training path cost
  double far_distance = -1;  // S::distance; < 0: system default (problem separation)
  double val_fraction = 0.1;
  std::uint64_t seed = 1;
  Json to_json() const;
  static PairOptions from_json(const Json& j, const std::string& where);
};

// Fills every "< 0 = default" field with the system's value (penalty_time needs the dataset).
PairOptions resolve_pair_options(const std::string& system, PairOptions o);

enum class PairKind : std::uint8_t { kPath = 0, kAugmented = 1, kCollision = 2, kUnreachable = 3 };

// Real (un-normalised) states, row-major.
struct PairSet {
  int state_dim = 0, control_dim = 0;
  std::vector<double> g_state, g_goal, g_target;  // generator
  std::vector<int> g_world;
  // The controller C: at each generator waypoint, the expert's control there and how long the
  // expert holds it from there (seconds; c_target rows are control_dim + 1 values), so that
  // holding it replays the expert to its next stored node. Goals augmented as for G.
  std::vector<double> c_state, c_goal, c_target;
  std::vector<int> c_world;
  std::vector<double> d_state, d_goal, d_label;  // discriminator
  std::vector<int> d_world;
  std::vector<PairKind> d_kind;
  std::size_t generator_size() const { return g_world.size(); }
  std::size_t controller_size() const { return c_world.size(); }
  std::size_t discriminator_size() const { return d_world.size(); }
};

struct TrainingPairs {
  PairOptions options;  // resolved
  PairSet train, val;
  int train_paths = 0, val_paths = 0, skipped_paths = 0;
  Json summary() const;
};

bool is_validation_path(int world, int problem, const PairOptions& o);

// Pairs of one path appended to `out` (exposed for tests). `world` is used for the dense
// re-propagation and the penalty samples; `rng_seed` drives augmentation and penalties.
void append_path_pairs(const std::string& system, const ExpertPath& p, const World& world,
                       const PairOptions& resolved, std::uint64_t rng_seed, PairSet& out);

// What G learns along one expert path: the path at every integration step (re-propagated as
// for the pairs; quaternions canonical) and the dense indices of its generator
// waypoints (every generator_interval, or the stored nodes), increasing, the last the goal.
// A G pair is (dense[waypoints[k]], goal) → dense[waypoints[k + 1]].
struct GeneratorTrack {
  int state_dim = 0;
  std::vector<double> dense;  // (steps + 1) × state_dim, start first
  std::vector<std::size_t> waypoints;
};
GeneratorTrack generator_track(const std::string& system, const ExpertPath& p, const World& world,
                               const PairOptions& resolved);

// All training-role paths of the dataset, split by path.
TrainingPairs make_training_pairs(const ExpertDataset& d, const PairOptions& o);

// Writes the pairs as .npy files (g_state, g_goal, g_target, g_world, d_*) under dir/{train,val}.
void write_pairs_npy(const TrainingPairs& pairs, const std::string& dir);

}  // namespace mpcmpnet
