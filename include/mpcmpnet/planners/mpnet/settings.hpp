#pragma once
// The settings of MPC-MPNetPath and MPC-MPNetTree (planners/mpnet.hpp): one small struct per
// stage and post-step, gathered in MpnetSettings. The `--params` keys (planners/params.hpp) are
// flat; docs/PLANNERS.md, "Parameter reference", maps them to these fields.
#include <algorithm>
#include <cstdint>

#include "mpcmpnet/planners/sst.hpp"
#include "mpcmpnet/steer/settings.hpp"
#include "mpcmpnet/systems/system.hpp"

namespace mpcmpnet {

// Stage 3: SST-like exploration with random controls (planners/mpnet/explore.hpp).
struct ExploreSettings {
  SstSettings sst;  // its goal bias, step range and goal check (radii: the tree's)
  // Path: stage-3 SST iterations per batch, run on the pool (one iteration count each batch, as
  // the Tree's NP). The Tree explores `batch` (MpnetSettings) per batch.
  int batch = 8;
  // SST*-style: every this many iterations (batches for the Tree) both radii shrink by
  // `shrink`, so a tree that SST's pruning keeps too sparse for a narrow passage becomes
  // RRT-like over time (0 = fixed radii).
  std::int64_t shrink_every = 0;
  // When this many iterations in a row (batches, as above) add no node to the tree, both radii
  // shrink by `shrink` too (0 = never). With fixed radii a tree boxed in next to an obstacle,
  // whose every new state falls in a witness cell held by a cheaper node, never grows again;
  // shrinking its cells lets it out (docs/PLANNERS.md).
  std::int64_t shrink_stalled = 0;
  double shrink = 0.5;
  // Every this many iterations (batches for the Tree), one is a stage-1 iteration instead (CEM
  // towards G's targets), so the learned sampler keeps working from the nodes that exploration
  // adds (0 = never: the stages run strictly in turn, as in the paper's discussion).
  std::int64_t learned_every = 0;
};

// Goal steering, for goal connection and polishing: CEM at the goal region, from the planner's
// CEM settings but with S's metric as the loss and a rollout ending as it enters the region,
// these many samples and segments, and segments of at most t_max seconds. The edge is cut where
// it first enters the region (planners/mpnet/goal_steps.hpp).
struct GoalSteerSettings {
  int samples = 8;
  int segments = 2;
  double t_max = 1.0;
};

// Goal connection: a node added within `radius` (S::distance) of the goal is steered at the
// goal region at the next iteration, newest first, up to `batch` a time (radius 0 = off). A
// learned or random edge that ends near the goal seldom ends in it; one steer from there often
// does (docs/PLANNERS.md).
struct GoalConnectSettings {
  double radius = 0;
  int batch = 8;
};

// Polishing, first-solution mode only: once a solution is found, of the `candidates` alive
// nodes nearest the goal the `nodes` of least cost + D's time-to-go (without D: the nearest)
// are steered at the goal region, and the cheapest plan found is returned. The first
// solution's time is then the end of polishing (nodes 0 = off).
struct PolishSettings {
  int nodes = 0;
  int candidates = 256;
};

// Improvement, first-solution mode only: a first solution that costs more than `ratio` × D's
// time-to-go from the start to the goal (the discriminator's estimate of the optimal cost) is
// not returned yet. The search goes on as in anytime mode until a solution within the ratio is
// found or for `iterations` more iterations (batches for the Tree), and polishing follows
// (ratio 0 = off; needs D). D's estimate tells a detour from a hard problem, so the time goes
// to the solutions worth it. An iteration budget keeps plans reproducible.
struct ImproveSettings {
  double ratio = 0;
  std::int64_t iterations = 2000;
};

struct MpnetSettings {
  CemSettings cem;  // steering (cem_defaults: Path or Tree column)
  double delta_near = 0.1;
  double delta_drain = 0.05;
  double goal_bias = 0.05;    // probability that the target is the goal itself
  int generator_samples = 5;  // Path: samples scored by D (1 = no discriminator)
  bool use_discriminator = true;
  int restart_after = 100;  // Path: jump after this many advances in a row
  int batch = 1;            // Tree: NP pairs per iteration
  // Tree: how many of the NP parents per batch are the active node nearest the goal (greedy,
  // like MPNetPath's chain) instead of BestNear of a random state (paper Alg. 3: none).
  int greedy_parents = 0;
  // Tree: a pair whose target is the goal (goal_bias) starts from the active node nearest the
  // goal instead of BestNear of a random state. Steering at a goal across the world seldom gets
  // there; from the tree's front it can (docs/PLANNERS.md).
  bool goal_bias_nearest = false;
  // Stage-wise exploration (iteration counts; Tree iterations are batches).
  std::int64_t stage1_iterations = 0;  // CEM towards G targets while it ≤ N1
  std::int64_t stage2_iterations = 0;  // random shooting towards G targets while it ≤ N2
  int shooting_rollouts = 32;          // rollouts per random-shooting steer
  // Stage 1 with a sampler that has a controller (planners/mpnet/controller.hpp): the share of
  // its steers (Tree: pairs; Path: steps) that roll out the controller's controls instead of
  // steering CEM at G's targets. Without a controller it is not used (and draws nothing).
  double controller_share = 1;
  // The controller's goal: G's target for the parent (C as a steer towards it; one G call per
  // batch as for CEM) instead of the query's goal.
  bool controller_to_generator = false;
  ExploreSettings explore;  // stage 3
  // Stages 1 and 2: an edge that passes through the goal region is first offered ended at its
  // first state there (as stage 3's goal_check_steps). CEM minimises the distance to its target
  // at the edge's end only, and a target near the goal can lie beyond the goal region. Off by
  // default: on the validation split, paths 0.3–3 % cheaper, each batch 6–8 % slower
  // (docs/PLANNERS.md).
  bool steer_goal_check_steps = false;
  // Steering threads (0 = all cores): Tree, the pairs of a batch; Path, the rollouts of its one
  // steer. Results do not depend on it.
  int threads = 0;
  // The post-steps.
  GoalSteerSettings goal_steer;
  GoalConnectSettings goal_connect;
  PolishSettings polish;
  ImproveSettings improve;
};

// The mechanism defaults, the same rules on every system. What a system's measurements changed
// is preset data (planners/presets.hpp: mpnet_defaults, models/presets/<system>.json).
template <System S>
MpnetSettings mpnet_mechanism_defaults(SteerMode mode) {
  MpnetSettings m;
  const bool path = mode == SteerMode::Path;
  // CEM's control Gaussian: centred on the control box, half its width.
  m.cem.mu_u.resize(S::kControlDim);
  m.cem.sigma_u.resize(S::kControlDim);
  for (int i = 0; i < S::kControlDim; ++i) {
    m.cem.mu_u[i] = 0.5 * (S::kControlLo[i] + S::kControlHi[i]);
    m.cem.sigma_u[i] = 0.5 * (S::kControlHi[i] - S::kControlLo[i]);
  }
  m.cem.loss = LossKind::Metric;
  // The Tree steers a batch of pairs per iteration; MP-Path scores G's samples with D.
  m.batch = path ? 1 : 16;
  m.generator_samples = path ? 5 : 1;
  m.stage1_iterations = path ? 3000 : 300;
  m.stage2_iterations = path ? 6000 : 600;
  // Stage 3 ends an edge at its first state in the goal region (SST keeps the end-state test).
  m.explore.sst.goal_check_steps = true;
  // A tree that stage 3 cannot grow shrinks its cells rather than stall for good.
  m.explore.shrink_stalled = 1000;
  // Goal connection from nodes within twice the goal radius.
  m.goal_connect.radius = 2 * S::kGoalRadius;
  return m;
}

namespace mpnet_detail {

enum class Stage { Cem, Shooting, Explore };

// The first iteration of stage 3.
inline std::int64_t explore_start(const MpnetSettings& s) {
  return std::max(s.stage1_iterations, s.stage2_iterations);
}

// The stage of iteration `it` (batches for the Tree).
inline Stage stage_of(std::int64_t it, const MpnetSettings& s) {
  if (it < s.stage1_iterations) return Stage::Cem;
  if (it < s.stage2_iterations) return Stage::Shooting;
  const std::int64_t every = s.explore.learned_every;
  const std::int64_t k = it - explore_start(s);
  if (every > 0 && k % every == every - 1) return Stage::Cem;
  return Stage::Explore;
}

}  // namespace mpnet_detail

}  // namespace mpcmpnet
