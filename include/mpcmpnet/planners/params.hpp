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
#include "mpcmpnet/planners/mpnet.hpp"
#include "mpcmpnet/planners/sst.hpp"

namespace mpcmpnet {

// Planner parameters from --params JSON. The reader remembers the keys it was asked for, so a
// key that no settings builder reads (a misspelt one) is reported instead of ignored, and the
// list of known keys is the builders' own, not a copy of it.
class ParamReader {
 public:
  // record_defaults: also keep each key's default (planner_parameter_defaults); off for the
  // readers that build a query's settings.
  // `where` names the source in errors ("--params", or a preset).
  explicit ParamReader(const Json& params, bool record_defaults = false,
                       std::string where = "--params")
      : params_(params), record_defaults_(record_defaults), where_(std::move(where)) {}

  // Numbers are checked by the shared validation layer (core/checked.hpp): type, whole-ness and
  // [lo, hi]; counts default to [0, 10^9] and reals to [0, 10^9] unless a key says otherwise.
  template <class T>
  void read(const char* key, T& field, double lo = 0, double hi = 1e9) {
    keys_.push_back(key);
    if (record_defaults_) defaults_.emplace_back(key, Json(field));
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

  const std::string& where() const { return where_; }

  // Every key read so far with the value its field held before reading (the default).
  const std::vector<std::pair<std::string, Json>>& defaults() const { return defaults_; }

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
  const Json& params_;
  std::vector<std::string> keys_;
  bool record_defaults_;
  std::string where_;
  std::vector<std::pair<std::string, Json>> defaults_;
};

// Every key of the MPC-MPNet planners (docs/PLANNERS.md, "Parameter reference") into `m`,
// checked; the keys the planners do not have are left to the caller (require_all_read).
template <System S>
void read_mpnet_params(ParamReader& r, MpnetSettings& m) {
  r.read("delta_near", m.delta_near, 0, 1e6);
  r.read("delta_drain", m.delta_drain, 0, 1e6);
  r.read("goal_bias", m.goal_bias, 0, 1);
  r.read("generator_samples", m.generator_samples, 1, 1e5);
  r.read("use_discriminator", m.use_discriminator);
  r.read("restart_after", m.restart_after);
  r.read("batch", m.batch, 1, 1e5);
  r.read("greedy_parents", m.greedy_parents);
  r.read("goal_bias_nearest", m.goal_bias_nearest);
  r.read("stage1_iterations", m.stage1_iterations);
  r.read("stage2_iterations", m.stage2_iterations);
  r.read("shooting_rollouts", m.shooting_rollouts, 1, 1e5);
  r.read("explore_shrink_every", m.explore_shrink_every);
  r.read("explore_shrink", m.explore_shrink, 1e-9, 1);
  r.read("explore_shrink_stalled", m.explore_shrink_stalled);
  r.read("explore_batch", m.explore_batch, 1, 1e5);
  r.read("explore_learned_every", m.explore_learned_every);
  r.read("goal_check_steps", m.exploration.goal_check_steps);
  r.read("explore_goal_bias", m.exploration.goal_bias, 0, 1);
  r.read("explore_min_steps", m.exploration.min_steps, 1, 1e6);
  r.read("explore_max_steps", m.exploration.max_steps, 1, 1e6);
  r.read("steer_goal_check_steps", m.steer_goal_check_steps);
  r.read("threads", m.threads, 0, 1024);
  r.read("goal_steer_samples", m.goal_steer_samples, 1, 1e5);
  r.read("goal_steer_segments", m.goal_steer_segments, 1, 100);
  r.read("goal_steer_t_max", m.goal_steer_t_max, 1e-9, 1e3);
  r.read("goal_connect_radius", m.goal_connect_radius);
  r.read("goal_connect_batch", m.goal_connect_batch, 1, 1e5);
  r.read("polish_nodes", m.polish_nodes);
  r.read("polish_candidates", m.polish_candidates, 1, 1e6);
  r.read("improve_ratio", m.improve_ratio);
  r.read("improve_iterations", m.improve_iterations);
  r.read("n_sample", m.cem.n_sample, 1, 1e5);
  r.read("n_elite", m.cem.n_elite, 1, 1e5);
  r.read("n_t", m.cem.n_t, 1, 100);
  r.read("max_it", m.cem.max_it, 1, 1e4);
  r.read("converge_r", m.cem.converge_r);
  r.read("t_max", m.cem.t_max, 1e-9, 1e4);
  r.read("step_size", m.cem.step_size, 0, 1);
  r.read("mu_t", m.cem.mu_t, 0, 1e3);
  r.read("sigma_t", m.cem.sigma_t, 0, 1e3);
  if (!(m.explore_shrink > 0 && m.explore_shrink <= 1))
    fail(r.where(),
         "explore_shrink must be in (0, 1] (got " + std::to_string(m.explore_shrink) + ")");
  if (m.explore_shrink_every < 0) fail(r.where(), "explore_shrink_every must be at least 0");
  if (m.explore_shrink_stalled < 0) fail(r.where(), "explore_shrink_stalled must be at least 0");
  if (!(m.exploration.goal_bias >= 0 && m.exploration.goal_bias <= 1))
    fail(r.where(), "explore_goal_bias must be in [0, 1]");
  // Stage 3's step range, unset (−1) ends as SST's; checked here so the error names the keys.
  if (const SstSettings e = fill_sst_defaults<S>(m.exploration);
      e.min_steps < 1 || e.max_steps < e.min_steps)
    fail(r.where(), "explore_min_steps and explore_max_steps need 1 <= min <= max (got " +
                        std::to_string(e.min_steps) + ", " + std::to_string(e.max_steps) + ")");
  if (m.explore_learned_every < 0) fail(r.where(), "explore_learned_every must be at least 0");
  if (m.explore_batch < 1) fail(r.where(), "explore_batch must be at least 1");
  if (m.goal_steer_samples < 1) fail(r.where(), "goal_steer_samples must be at least 1");
  if (m.goal_steer_segments < 1) fail(r.where(), "goal_steer_segments must be at least 1");
  if (!(m.goal_steer_t_max > 0)) fail(r.where(), "goal_steer_t_max must be positive");
  if (!(m.goal_connect_radius >= 0)) fail(r.where(), "goal_connect_radius must be at least 0");
  if (m.goal_connect_batch < 1) fail(r.where(), "goal_connect_batch must be at least 1");
  if (m.polish_nodes < 0) fail(r.where(), "polish_nodes must be at least 0");
  if (m.polish_candidates < 1) fail(r.where(), "polish_candidates must be at least 1");
  if (!(m.improve_ratio >= 0)) fail(r.where(), "improve_ratio must be at least 0");
  if (m.improve_iterations < 0) fail(r.where(), "improve_iterations must be at least 0");
  // The CEM table's per-system entries: the control Gaussian, the loss and its weights.
  r.read("mu_u", m.cem.mu_u);
  r.read("sigma_u", m.cem.sigma_u);
  std::string loss = loss_kind_name(m.cem.loss);
  r.read("loss", loss);
  m.cem.loss = parse_loss_kind(loss, r.where() + ": \"loss\"");
  r.read("weights", m.cem.weights);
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
