#pragma once
// CEM-MPC steering parameters (docs/PLANNERS.md), for the two uses: Path (one pair at a time,
// the MPC-MPNetPath planner) and Tree (batches of pairs). The per-system values, the original
// study's table among them, are preset data (planners/presets.hpp: cem_defaults).
#include <string>
#include <type_traits>
#include <vector>

#include "mpcmpnet/systems/registry.hpp"

namespace mpcmpnet {

enum class SteerMode { Path, Tree };

// "path" / "tree" (case-sensitive); anything else fails naming `where`.
SteerMode parse_steer_mode(const std::string& text, const std::string& where);
const char* steer_mode_name(SteerMode m);

// Terminal loss of a rollout against the target.
enum class LossKind {
  Metric,      // S::distance(x, target)
  WeightedL1,  // Σ w_i·|Δ_i|, angles wrapped
  WeightedL2,  // sqrt(Σ w_i·Δ_i²), angles wrapped
};
const char* loss_kind_name(LossKind k);
// "metric", "weighted_l1" or "weighted_l2"; anything else fails naming `where`.
LossKind parse_loss_kind(const std::string& text, const std::string& where);

struct CemSettings {
  int n_sample = 32;        // sequences per iteration
  int n_elite = 4;          // elites kept per iteration
  int n_t = 1;              // segments per sequence (constant control + duration each)
  int max_it = 3;           // stop after this many iterations without improvement of the best loss
  int max_total_it = 20;    // hard cap on iterations (ours; the original has none)
  double converge_r = 0.1;  // stop / end a rollout when the loss is below this
  std::vector<double> mu_u, sigma_u;  // initial control Gaussian (control dim each)
  double mu_t = 0.2, sigma_t = 0.4;   // initial duration Gaussian (seconds)
  double t_max = 1.0;                 // durations are clipped to [0, t_max]
  double step_size = 0.8;             // s in μ ← s·mean + (1−s)·μ (also for σ)
  LossKind loss = LossKind::Metric;
  std::vector<double> weights;        // state dim; empty = all ones (unused for Metric)
  double collision_penalty = 1000.0;  // added when a rollout hits an obstacle or leaves bounds
};

// Throws Error("<where>: …") naming the first bad field.
void validate_cem_settings(const CemSettings& s, int state_dim, int control_dim,
                           const std::string& where);

}  // namespace mpcmpnet
