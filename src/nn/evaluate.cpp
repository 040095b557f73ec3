// Model diagnosis (include/mpcmpnet/nn/evaluate.hpp).
#include "mpcmpnet/nn/evaluate.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "mpcmpnet/bench/bench.hpp"
#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/core/timer.hpp"
#include "mpcmpnet/data/state_rows.hpp"
#include "mpcmpnet/nn/chain.hpp"
#include "mpcmpnet/nn/train.hpp"
#include "mpcmpnet/systems/registry.hpp"

namespace mpcmpnet {

namespace {

// bench::describe's statistics, with 0 for an empty set.
double median(std::vector<double> v) {
  return v.empty() ? 0 : bench::describe(std::move(v)).median;
}
double mean(std::vector<double> v) {
  return v.empty() ? 0 : bench::describe(std::move(v)).mean;
}
double percent_within(const std::vector<double>& v, double t) {
  const auto n = std::count_if(v.begin(), v.end(), [t](double r) { return r <= t; });
  return 100.0 * static_cast<double>(n) / static_cast<double>(std::max<std::size_t>(1, v.size()));
}

template <System S>
void evaluate(const ExpertDataset& d, NeuralModels& models, const PairOptions& pair_options,
              const CemSettings& cem, const EvaluateOptions& o, ModelEvaluation& r) {
  using State = typename S::State;
  Rng rng(o.seed);
  std::vector<double> g_err, stay_err, g_step, g_hit, next_hit, closest, cost_ratio, stuck_link;
  std::vector<double> d_pred, d_true, d_rel, d_start, c_closest, cd_closest, cd_cost;
  r.controller = models.has_controller();
  int g_invalid = 0, last_world = -1;
  r.generator_interval = pair_options.generator_interval;
  auto propose = [&](const State& x, const State& goal) {
    return propose_next<S>(models, x, goal, rng);
  };
  for (const ExpertPath& p : d.paths) {
    if (r.paths >= o.paths) break;
    if (p.test != (o.role == "test") || p.segments() < 1) continue;
    if (o.validation_only && !is_validation_path(p.world, p.problem, pair_options)) continue;
    ++r.paths;
    const World& w = d.worlds.at(p.world);
    if (p.world != last_world) models.set_world(d.voxels.at(p.world)), last_world = p.world;
    const State goal = state_row<S>(p.states, static_cast<std::size_t>(p.segments()));
    // 1 + 2: this path's generator pairs.
    PairSet pairs;
    append_path_pairs(d.system, p, w, pair_options, o.seed, pairs);
    for (std::size_t k = 0; k < pairs.generator_size(); ++k) {
      const State x = state_row<S>(pairs.g_state, k), next = state_row<S>(pairs.g_target, k);
      const State g = propose(x, goal);
      g_err.push_back(S::distance(g, next));
      stay_err.push_back(S::distance(x, next));
      g_step.push_back(S::distance(x, g));
      ++r.generator_pairs;
      if (!is_valid<S>(g, w)) ++g_invalid;
      const SteerEdge<S> to_g = cem_steer<S>(w, x, g, cem, rng);
      const SteerEdge<S> to_next = cem_steer<S>(w, x, next, cem, rng);
      // Relative miss: 0 = reached, 1 = no closer than where it started.
      const double dg = std::max(S::distance(x, g), 1e-12);
      const double dn = std::max(S::distance(x, next), 1e-12);
      g_hit.push_back(std::min(1.0, (to_g.valid ? to_g.distance : dg) / dg));
      next_hit.push_back(std::min(1.0, (to_next.valid ? to_next.distance : dn) / dn));
    }
    // 3: D on the path's states towards its goal.
    {
      std::vector<double> xs, h;
      for (std::size_t k = 0; k < pairs.discriminator_size(); ++k) {
        if (pairs.d_kind[k] != PairKind::kPath) continue;
        xs.insert(xs.end(), pairs.d_state.begin() + k * S::kStateDim,
                  pairs.d_state.begin() + (k + 1) * S::kStateDim);
        d_true.push_back(pairs.d_label[k]);
      }
      const int n = static_cast<int>(xs.size() / S::kStateDim);
      h.resize(static_cast<std::size_t>(n));
      if (n > 0) models.score(xs.data(), n, goal.data(), h.data());
      for (int k = 0; k < n; ++k) {
        const double t = d_true[d_true.size() - n + k];
        d_pred.push_back(h[k]);
        if (t > 0) d_rel.push_back(std::abs(h[k] - t) / t);
      }
      const State start = state_row<S>(p.states, 0);
      double h0 = 0;
      models.score(start.data(), 1, goal.data(), &h0);
      d_start.push_back(h0 / p.cost);
    }
    // 4: chains from the start.
    const int max_links = o.chain_factor * p.segments() + 10;
    State x = state_row<S>(p.states, 0);
    for (int i = 0;; ++i) {
      if (S::distance(x, goal) <= S::kGoalRadius) {
        ++r.g_alone_reached;
        break;
      }
      if (i == max_links) break;
      x = propose(x, goal);
    }
    const ChainOutcome c = run_chain<S>(w, models, state_row<S>(p.states, 0), goal, cem,
                                        o.goal_bias, max_links, rng, [](const State&, int) {});
    if (models.has_controller()) {
      const State start = state_row<S>(p.states, 0);
      const ChainOutcome c1 = run_controller_chain<S>(w, models, start, goal, 1, max_links, rng);
      const ChainOutcome cd =
          run_controller_chain<S>(w, models, start, goal, r.controller_samples, max_links, rng);
      r.c_reached += c1.reached;
      r.cd_reached += cd.reached;
      c_closest.push_back(c1.closest);
      cd_closest.push_back(cd.closest);
      if (cd.reached) cd_cost.push_back(cd.cost / p.cost);
    }
    r.reached += c.reached;
    closest.push_back(c.closest);
    if (c.reached) cost_ratio.push_back(c.cost / p.cost);
    if (c.stuck) {
      ++r.stuck;
      stuck_link.push_back(c.links - 1);
      r.stuck_no_motion += c.status == SteerStatus::NoValidMotion;
      r.stuck_no_progress += c.status == SteerStatus::NoProgress;
    }
  }
  r.g_error = median(g_err);
  r.stay_error = median(stay_err);
  r.g_step = median(g_step);
  r.g_invalid_percent = 100.0 * g_invalid / std::max(1, r.generator_pairs);
  r.to_g = median(g_hit);
  r.to_g_within = percent_within(g_hit, 0.25);
  r.to_next = median(next_hit);
  r.to_next_within = percent_within(next_hit, 0.25);
  r.d_states = static_cast<int>(d_pred.size());
  r.d_spearman = d_pred.size() > 1 ? spearman(d_pred, d_true) : 0;
  r.d_relative_error = median(d_rel);
  r.d_start_ratio = mean(d_start);
  r.mean_closest = mean(closest);
  r.cost_ratio = mean(cost_ratio);
  r.stuck_link = median(stuck_link);
  r.c_mean_closest = mean(c_closest);
  r.cd_mean_closest = mean(cd_closest);
  r.cd_cost_ratio = mean(cd_cost);
}

}  // namespace

void check_evaluate_options(const EvaluateOptions& o) {
  if (o.role != "test" && o.role != "train") fail("--role", "must be test or train");
  if (o.validation_only && o.role != "train")
    fail("--split", "validation selects training-role paths: use it with --role train");
  if (o.paths < 1) fail("--paths", "must be at least 1");
  if (o.chain_factor < 1) fail("--chain-factor", "must be at least 1");
}

ModelEvaluation evaluate_model(const ExpertDataset& d, NeuralModels& models,
                               const PairOptions& pairs, const CemSettings& cem,
                               const EvaluateOptions& o) {
  check_evaluate_options(o);
  const Stopwatch clock;
  ModelEvaluation r;
  visit_system(d.system, [&](auto s) { evaluate<decltype(s)>(d, models, pairs, cem, o, r); });
  if (r.paths == 0)
    fail("--data", d.dir + " has no solved " + o.role + " paths" +
                       (o.validation_only ? " in the validation split" : ""));
  r.seconds = clock.seconds();
  return r;
}

}  // namespace mpcmpnet
