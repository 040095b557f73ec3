#pragma once
// The learned planners' parameters by name: the one reader of `--params`, of bench's
// PLANNER=JSON, of OMPL's ParamSet and of the per-system presets (planners/presets.hpp).
#include <algorithm>
#include <cmath>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "mpcmpnet/core/checked.hpp"
#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/planners/mpnet/settings.hpp"
#include "mpcmpnet/planners/sst.hpp"

namespace mpcmpnet {

// Planner parameters from --params JSON. The reader remembers the keys it was asked for, so a
// key that no settings builder reads (a misspelt one) is reported instead of ignored, and the
// list of known keys is the builders' own, not a copy of it.
class ParamReader {
 public:
  // record: also keep each key's declaration with its default (planner_parameters); off for
  // the readers that build a query's settings.
  // `where` names the source in errors ("--params", or a preset).
  explicit ParamReader(const Json& params, bool record = false, std::string where = "--params")
      : params_(params), record_(record), where_(std::move(where)) {}

  // Declares the parameter `key` (its type is the field's, its default the field's value) and
  // reads it if given. Numbers are checked by the shared validation layer (core/checked.hpp):
  // type, whole-ness and [lo, hi].
  template <class T>
  void read(const char* key, T& field, double lo, double hi, const char* doc) {
    keys_.push_back(key);
    if (record_) infos_.push_back(declare(key, field, lo, hi, doc));
    if (!params_.is_object()) return;
    auto it = params_.find(key);
    if (it == params_.end()) return;
    const std::string what = where_ + ": \"" + key + "\"";
    if constexpr (std::is_arithmetic_v<T>) {
      field = json_field<T>(*it, what, lo, hi);
    } else {
      try {
        field = it->template get<T>();
      } catch (const std::exception&) {
        fail(what, "has the wrong type (got " + it->dump() + ")");
      }
    }
  }
  // Counts and reals in [0, 10^9]; booleans, strings and lists unranged.
  template <class T>
  void read(const char* key, T& field, const char* doc) {
    read(key, field, 0, 1e9, doc);
  }

  const std::string& where() const { return where_; }

  // Every parameter declared so far, with the value its field held before reading (the default).
  const std::vector<ParamInfo>& declared() const { return infos_; }

  void require_all_read(const std::string& planner) const {
    if (!params_.is_object()) return;
    for (auto it = params_.begin(); it != params_.end(); ++it) {
      if (std::find(keys_.begin(), keys_.end(), it.key()) != keys_.end()) continue;
      std::string list;
      for (const std::string& k : keys_) list += (list.empty() ? "" : ", ") + k;
      fail(where_,
           "\"" + it.key() + "\" is not a parameter of " + planner + " (known: " + list + ")");
    }
  }

 private:
  template <class T>
  static ParamInfo declare(const char* key, const T& field, double lo, double hi, const char* doc) {
    ParamInfo i;
    i.key = key;
    i.doc = doc;
    i.default_value = Json(field);
    if constexpr (std::is_same_v<T, bool>) {
      i.type = "bool";
    } else if constexpr (std::is_integral_v<T>) {
      i.type = "int";
    } else if constexpr (std::is_floating_point_v<T>) {
      i.type = "real";
    } else if constexpr (std::is_same_v<T, std::string>) {
      i.type = "string";
    } else {
      i.type = "list of reals";
    }
    i.ranged = std::is_arithmetic_v<T> && !std::is_same_v<T, bool>;
    i.lo = lo;
    i.hi = hi;
    return i;
  }

  const Json& params_;
  std::vector<std::string> keys_;
  bool record_;
  std::string where_;
  std::vector<ParamInfo> infos_;
};

// Every key of the MPC-MPNet planners (docs/PLANNERS.md, "Parameter reference") into `m`,
// checked; the keys the planners do not have are left to the caller (require_all_read).
template <System S>
void read_mpnet_params(ParamReader& r, MpnetSettings& m) {
  r.read("delta_near", m.delta_near, 0, 1e6, "the tree's BestNear radius δ_near (all stages)");
  r.read("delta_drain", m.delta_drain, 0, 1e6, "the tree's witness radius δ_drain (all stages)");
  r.read("goal_bias", m.goal_bias, 0, 1, "probability that a learned target is the goal itself");
  r.read("generator_samples", m.generator_samples, 1, 1e5,
         "Path: G samples per step, ranked by D (1 without D)");
  r.read("use_discriminator", m.use_discriminator,
         "use D to rank targets and polishing candidates and for the improvement");
  r.read("restart_after", m.restart_after,
         "Path: jump to a random state's BestNear after this many advances in a row");
  r.read("batch", m.batch, 1, 1e5,
         "Tree: NP, (parent, target) pairs per iteration (and stage-3 iterations per batch)");
  r.read("greedy_parents", m.greedy_parents,
         "Tree: how many of the NP parents are the active node nearest the goal");
  r.read("goal_bias_nearest", m.goal_bias_nearest,
         "Tree: a goal-targeted pair starts from the active node nearest the goal");
  r.read("stage1_iterations", m.stage1_iterations,
         "N1: CEM towards G's targets while the iteration < N1");
  r.read("stage2_iterations", m.stage2_iterations,
         "N2: random shooting towards G's targets while the iteration < N2");
  r.read("shooting_rollouts", m.shooting_rollouts, 1, 1e5,
         "rollouts per random-shooting steer (stage 2)");
  r.read("controller_share", m.controller_share, 0, 1,
         "stage 1, a model with a controller: share of steers that roll out its control");
  r.read("controller_to_generator", m.controller_to_generator,
         "stage 1: the controller steers towards G's target instead of the goal");
  r.read("explore_shrink_every", m.explore.shrink_every,
         "stage 3: shrink both radii every this many iterations (0 = never)");
  r.read("explore_shrink", m.explore.shrink, 1e-9, 1, "factor of a stage-3 radius shrink");
  r.read("explore_shrink_stalled", m.explore.shrink_stalled,
         "stage 3: shrink after this many iterations in a row without a new node (0 = never)");
  r.read("explore_batch", m.explore.batch, 1, 1e5,
         "Path: stage-3 iterations per batch (the Tree uses batch)");
  r.read("explore_learned_every", m.explore.learned_every,
         "stage 3: every N-th iteration is a stage-1 iteration instead (0 = never)");
  r.read("goal_check_steps", m.explore.sst.goal_check_steps,
         "stage 3: test the goal after every step and end the edge there");
  r.read("explore_goal_bias", m.explore.sst.goal_bias, 0, 1,
         "stage 3: probability that a sample is the goal (0 draws no extra random number)");
  r.read("explore_min_steps", m.explore.sst.min_steps, 1, 1e6,
         "stage 3: shortest edge in steps (need 1 <= min <= max)");
  r.read("explore_max_steps", m.explore.sst.max_steps, 1, 1e6, "stage 3: longest edge in steps");
  r.read("steer_goal_check_steps", m.steer_goal_check_steps,
         "stages 1-2: an edge that crosses the goal region is cut at its first state there");
  r.read("threads", m.threads, 0, 1024,
         "steering threads (0 = all cores); results do not depend on it");
  r.read("goal_steer_samples", m.goal_steer.samples, 1, 1e5,
         "CEM samples of a goal-connection steer");
  r.read("goal_steer_segments", m.goal_steer.segments, 1, 100,
         "segments of a goal-connection steer");
  r.read("goal_steer_t_max", m.goal_steer.t_max, 1e-9, 1e3, "longest goal-steer segment, s");
  r.read("goal_connect_radius", m.goal_connect.radius,
         "goal-steer the nodes added within this distance of the goal (0 = off)");
  r.read("goal_connect_batch", m.goal_connect.batch, 1, 1e5,
         "goal-connection steers per iteration, newest nodes first");
  r.read("polish_nodes", m.polish.nodes,
         "nodes goal-steered when polishing a first solution (0 = off)");
  r.read("polish_candidates", m.polish.candidates, 1, 1e6,
         "the alive nodes nearest the goal that polishing ranks by D");
  r.read("improve_ratio", m.improve.ratio,
         "improve a first solution dearer than this × D(start) (0 = off)");
  r.read("improve_iterations", m.improve.iterations, "the improvement's iteration budget");
  r.read("n_sample", m.cem.n_sample, 1, 1e5, "CEM: control sequences per iteration");
  r.read("n_elite", m.cem.n_elite, 1, 1e5, "CEM: elites per update (at most n_sample)");
  r.read("n_t", m.cem.n_t, 1, 100, "CEM: segments per sequence");
  r.read("max_it", m.cem.max_it, 1, 1e4,
         "CEM: stop after this many iterations without a better best loss");
  r.read("converge_r", m.cem.converge_r,
         "CEM: stop (and end a rollout) when the loss is below this");
  r.read("t_max", m.cem.t_max, 1e-9, 1e4, "CEM: longest segment, s");
  r.read("step_size", m.cem.step_size, 0, 1, "CEM: smoothing of the Gaussian update");
  r.read("mu_t", m.cem.mu_t, 0, 1e3, "CEM: mean of the initial duration Gaussian, s");
  r.read("sigma_t", m.cem.sigma_t, 0, 1e3,
         "CEM: standard deviation of the initial duration Gaussian, s");
  if (!(m.explore.shrink > 0 && m.explore.shrink <= 1))
    fail(r.where(),
         "explore_shrink must be in (0, 1] (got " + std::to_string(m.explore.shrink) + ")");
  if (m.explore.shrink_every < 0) fail(r.where(), "explore_shrink_every must be at least 0");
  if (m.explore.shrink_stalled < 0) fail(r.where(), "explore_shrink_stalled must be at least 0");
  if (!(m.explore.sst.goal_bias >= 0 && m.explore.sst.goal_bias <= 1))
    fail(r.where(), "explore_goal_bias must be in [0, 1]");
  // Stage 3's step range, unset (−1) ends as SST's; checked here so the error names the keys.
  if (const SstSettings e = fill_sst_defaults<S>(m.explore.sst);
      e.min_steps < 1 || e.max_steps < e.min_steps)
    fail(r.where(), "explore_min_steps and explore_max_steps need 1 <= min <= max (got " +
                        std::to_string(e.min_steps) + ", " + std::to_string(e.max_steps) + ")");
  if (m.explore.learned_every < 0) fail(r.where(), "explore_learned_every must be at least 0");
  if (m.explore.batch < 1) fail(r.where(), "explore_batch must be at least 1");
  if (m.goal_steer.samples < 1) fail(r.where(), "goal_steer_samples must be at least 1");
  if (m.goal_steer.segments < 1) fail(r.where(), "goal_steer_segments must be at least 1");
  if (!(m.goal_steer.t_max > 0)) fail(r.where(), "goal_steer_t_max must be positive");
  if (!(m.goal_connect.radius >= 0)) fail(r.where(), "goal_connect_radius must be at least 0");
  if (m.goal_connect.batch < 1) fail(r.where(), "goal_connect_batch must be at least 1");
  if (m.polish.nodes < 0) fail(r.where(), "polish_nodes must be at least 0");
  if (m.polish.candidates < 1) fail(r.where(), "polish_candidates must be at least 1");
  if (!(m.improve.ratio >= 0)) fail(r.where(), "improve_ratio must be at least 0");
  if (m.improve.iterations < 0) fail(r.where(), "improve_iterations must be at least 0");
  // The CEM table's per-system entries: the control Gaussian, the loss and its weights.
  r.read("mu_u", m.cem.mu_u, "CEM: initial control Gaussian's mean (one per control)");
  r.read("sigma_u", m.cem.sigma_u,
         "CEM: initial control Gaussian's standard deviation (one per control)");
  std::string loss = loss_kind_name(m.cem.loss);
  r.read("loss", loss, "CEM's terminal loss: metric, weighted_l1 or weighted_l2");
  m.cem.loss = parse_loss_kind(loss, r.where() + ": \"loss\"");
  r.read("weights", m.cem.weights, "the weighted losses' per-state weights ([] = all ones)");
  constexpr auto nu = static_cast<std::size_t>(S::kControlDim);
  constexpr auto nx = static_cast<std::size_t>(S::kStateDim);
  if (m.cem.mu_u.size() != nu || m.cem.sigma_u.size() != nu)
    fail(r.where(), "\"mu_u\" and \"sigma_u\" need " + std::to_string(nu) + " values each");
  if (!m.cem.weights.empty() && m.cem.weights.size() != nx)
    fail(r.where(), "\"weights\" needs " + std::to_string(nx) + " values (or none)");
  for (const auto* v : {&m.cem.mu_u, &m.cem.sigma_u, &m.cem.weights})
    for (double x : *v)
      if (!std::isfinite(x) || (v != &m.cem.mu_u && x < 0))
        fail(r.where(), "\"mu_u\" must be finite, \"sigma_u\" and \"weights\" finite and >= 0");
}

}  // namespace mpcmpnet
