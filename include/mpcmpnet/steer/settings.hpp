#pragma once
// CEM-MPC steering parameters (docs/PLANNERS.md) and the original study's per-system table, for
// the two uses: Path (one pair at a time, the MPC-MPNetPath planner) and Tree (batches of pairs).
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
  Metric,      // S::distance(x, target) (quadrotor)
  WeightedL1,  // Σ w_i·|Δ_i|, angles wrapped (acrobot)
  WeightedL2,  // sqrt(Σ w_i·Δ_i²), angles wrapped (cart-pole, car)
};
const char* loss_kind_name(LossKind k);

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
  int batch_np = 1;                   // pairs per batch the planner uses (the table's "batch NP")
};

// Throws Error("<where>: …") naming the first bad field.
void validate_cem_settings(const CemSettings& s, int state_dim, int control_dim,
                           const std::string& where);

// The original study's per-system table (Path and Tree columns).
template <System S>
CemSettings cem_defaults(SteerMode mode) {
  CemSettings c;
  const bool path = mode == SteerMode::Path;
  if constexpr (std::is_same_v<S, Acrobot>) {
    c.batch_np = path ? 1 : 64;
    c.n_sample = path ? 64 : 32;
    c.n_elite = 4;
    c.n_t = path ? 1 : 3;
    c.max_it = 3;
    c.converge_r = 0.1;
    c.mu_u = {0.0};
    c.sigma_u = {path ? 6.0 : 4.0};
    c.mu_t = path ? 0.2 : 0.1;
    c.sigma_t = path ? 0.4 : 0.5;
    c.t_max = path ? 2.0 : 0.5;
    c.step_size = path ? 0.75 : 0.8;
    c.loss = LossKind::WeightedL1;
    c.weights = path ? std::vector<double>{1, 1, 0.2, 0.2} : std::vector<double>{1, 1, 0.5, 0.5};
  } else if constexpr (std::is_same_v<S, CartPole>) {
    c.batch_np = path ? 1 : 128;
    c.n_sample = 32;
    c.n_elite = path ? 2 : 4;
    c.n_t = 1;
    c.max_it = path ? 5 : 3;
    c.converge_r = path ? 1e-3 : 0.1;
    c.mu_u = {0.0};
    c.sigma_u = {400.0};
    c.mu_t = 0.4;
    c.sigma_t = 0.5;
    c.t_max = path ? 1.0 : 0.6;
    c.step_size = path ? 1.0 : 0.8;
    c.loss = LossKind::WeightedL2;
    c.weights = {1, 0.5, 1, 0.5};
  } else if constexpr (std::is_same_v<S, Car>) {
    c.batch_np = path ? 1 : 128;
    c.n_sample = 32;
    c.n_elite = 4;
    c.n_t = path ? 2 : 4;
    c.max_it = 3;
    c.converge_r = 1e-5;
    c.mu_u = {1.0, 0.0};
    c.sigma_u = {1.0, 0.5};
    c.mu_t = path ? 0.3 : 0.25;
    c.sigma_t = path ? 0.5 : 0.25;
    c.t_max = path ? 1.0 : 0.5;
    c.step_size = 0.8;
    c.loss = LossKind::WeightedL2;
    c.weights = {1, 1, 1};
  } else if constexpr (std::is_same_v<S, Quadrotor>) {
    c.batch_np = path ? 1 : 128;
    c.n_sample = 32;
    c.n_elite = 4;
    c.n_t = path ? 1 : 2;
    c.max_it = path ? 5 : 3;
    c.converge_r = 1e-10;
    c.mu_u = {-10.0, 0.0, 0.0, 0.0};
    c.sigma_u = {15.0, 1.0, 1.0, 1.0};
    c.mu_t = path ? 0.25 : 0.4;
    c.sigma_t = path ? 0.25 : 0.4;
    c.t_max = path ? 1.0 : 0.8;
    c.step_size = path ? 1.0 : 0.8;
    c.loss = LossKind::Metric;
    c.weights = {};
  } else {
    // A system outside the table: centred Gaussians over the control box, metric loss.
    c.mu_u.resize(S::kControlDim);
    c.sigma_u.resize(S::kControlDim);
    for (int i = 0; i < S::kControlDim; ++i) {
      c.mu_u[i] = 0.5 * (S::kControlLo[i] + S::kControlHi[i]);
      c.sigma_u[i] = 0.5 * (S::kControlHi[i] - S::kControlLo[i]);
    }
    c.loss = LossKind::Metric;
  }
  return c;
}

}  // namespace mpcmpnet
