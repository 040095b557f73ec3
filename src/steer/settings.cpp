#include "mpcmpnet/steer/settings.hpp"

#include <cmath>

namespace mpcmpnet {

SteerMode parse_steer_mode(const std::string& text, const std::string& where) {
  if (text == "path") return SteerMode::Path;
  if (text == "tree") return SteerMode::Tree;
  fail(where, "unknown steering mode '" + text + "' (expected path or tree)");
}

const char* steer_mode_name(SteerMode m) {
  return m == SteerMode::Path ? "path" : "tree";
}

const char* loss_kind_name(LossKind k) {
  switch (k) {
    case LossKind::Metric:
      return "metric";
    case LossKind::WeightedL1:
      return "weighted_l1";
    case LossKind::WeightedL2:
      return "weighted_l2";
  }
  return "?";
}

LossKind parse_loss_kind(const std::string& text, const std::string& where) {
  for (const LossKind k : {LossKind::Metric, LossKind::WeightedL1, LossKind::WeightedL2})
    if (text == loss_kind_name(k)) return k;
  fail(where, "unknown loss '" + text + "' (expected metric, weighted_l1 or weighted_l2)");
}

void validate_cem_settings(const CemSettings& s, int state_dim, int control_dim,
                           const std::string& where) {
  auto bad = [&](const std::string& what) { fail(where, "CEM settings: " + what); };
  if (s.n_sample < 1) bad("n_sample must be at least 1");
  if (s.n_elite < 1 || s.n_elite > s.n_sample) bad("n_elite must be in [1, n_sample]");
  if (s.n_t < 1 || s.n_t > 1000) bad("n_t must be in [1, 1000]");
  if (s.max_it < 1) bad("max_it must be at least 1");
  if (s.max_total_it < 1) bad("max_total_it must be at least 1");
  if (!std::isfinite(s.converge_r) || s.converge_r < 0) bad("converge_r must be finite and >= 0");
  if (static_cast<int>(s.mu_u.size()) != control_dim)
    bad("mu_u has " + std::to_string(s.mu_u.size()) + " values, expected " +
        std::to_string(control_dim));
  if (static_cast<int>(s.sigma_u.size()) != control_dim)
    bad("sigma_u has " + std::to_string(s.sigma_u.size()) + " values, expected " +
        std::to_string(control_dim));
  for (int i = 0; i < control_dim; ++i) {
    if (!std::isfinite(s.mu_u[i])) bad("mu_u must be finite");
    if (!std::isfinite(s.sigma_u[i]) || s.sigma_u[i] < 0) bad("sigma_u must be finite and >= 0");
  }
  if (!std::isfinite(s.mu_t)) bad("mu_t must be finite");
  if (!std::isfinite(s.sigma_t) || s.sigma_t < 0) bad("sigma_t must be finite and >= 0");
  if (!std::isfinite(s.t_max) || s.t_max < 0 || s.t_max > 1e4) bad("t_max must be in [0, 1e4]");
  if (!std::isfinite(s.step_size) || s.step_size < 0 || s.step_size > 1)
    bad("step_size must be in [0, 1]");
  if (!s.weights.empty()) {
    if (static_cast<int>(s.weights.size()) != state_dim)
      bad("weights has " + std::to_string(s.weights.size()) + " values, expected " +
          std::to_string(state_dim) + " (or none)");
    for (double w : s.weights)
      if (!std::isfinite(w) || w < 0) bad("weights must be finite and >= 0");
  }
  if (!std::isfinite(s.collision_penalty) || s.collision_penalty < 0)
    bad("collision_penalty must be finite and >= 0");
}

}  // namespace mpcmpnet
