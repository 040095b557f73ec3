// mpcmpnet evaluate: where a trained model helps and where it fails, on held-out expert paths.
// The learned stages of the planners (docs/PLANNERS.md) chain "G proposes a target, CEM steers
// towards it". This command measures the two links separately and the chain as a whole:
//   1. generator: distance of G's sample from the expert's next node, against "next = current";
//   2. steering: how close CEM (the planner's settings) gets to G's target, and to the expert's
//      next node, from the expert's nodes;
//   3. chains from the start without a tree, towards the goal: G alone (no dynamics, as a
//      sanity check of what G learned), and G + CEM (what stage 1 does along one branch).
#ifdef MPCMPNET_HAVE_NN
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "commands.hpp"
#include "mpcmpnet/bench/bench.hpp"
#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/core/timer.hpp"
#include "mpcmpnet/data/pairs.hpp"
#include "mpcmpnet/nn/dagger.hpp"
#include "mpcmpnet/nn/models.hpp"
#include "mpcmpnet/planners/mpnet.hpp"
#include "mpcmpnet/planning/planning.hpp"
#include "mpcmpnet/systems/registry.hpp"

namespace mpcmpnet::cli {

namespace {

struct EvaluateOptions {
  std::string data_dir, model_dir, role = "test", mode = "tree";
  std::string split = "all";  // train role: all, or the validation split's paths only
  int paths = 50;
  int chain_factor = 3;  // a chain may take chain_factor × the expert's segment count
  std::uint64_t seed = 1;
  std::string params;  // the planner's --params (JSON): its CEM settings and goal bias
};

// bench::describe's statistics, with 0 for an empty set (printed as 0, not nan).
double median(std::vector<double> v) {
  return v.empty() ? 0 : bench::describe(std::move(v)).median;
}
double mean(std::vector<double> v) {
  return v.empty() ? 0 : bench::describe(std::move(v)).mean;
}

template <System S>
typename S::State state_at(const ExpertPath& p, int k) {
  typename S::State x;
  for (int i = 0; i < S::kStateDim; ++i)
    x[i] = p.states[static_cast<std::size_t>(k) * S::kStateDim + i];
  return x;
}

template <System S>
void evaluate(const ExpertDataset& d, NeuralModels& models, const EvaluateOptions& o,
              const MpnetSettings& planner) {
  using State = typename S::State;
  const CemSettings& cem = planner.cem;
  Rng rng(o.seed);
  std::vector<double> g_err, stay_err, g_step, g_hit, next_hit;
  int g_collide = 0, g_total = 0;
  int chain_g_ok = 0, chain_cem_ok = 0, chain_cem_stuck = 0, evaluated = 0;
  std::vector<double> chain_cem_closest, chain_cem_cost_ratio, chain_stuck_link;
  int stuck_no_motion = 0, stuck_no_progress = 0;
  int last_world = -1;
  const Stopwatch clock;
  // The pairs as the model was trained on them (its re-sampling interval), towards the path's
  // own goal only, as the planners ask G.
  const PairOptions pair_options = trained_generator_pair_options(models, d.system, o.model_dir);
  // G's sample for (x, goal), projected into the state bounds as the planners do.
  auto propose = [&](const State& x, const State& goal) {
    State g;
    models.sample_next(x.data(), 1, goal.data(), g.data(), rng.next());
    S::project(g);
    return g;
  };
  for (const ExpertPath& p : d.paths) {
    if (evaluated >= o.paths) break;
    if (p.test != (o.role == "test") || p.segments() < 1) continue;
    if (o.split == "validation" && !is_validation_path(p.world, p.problem, pair_options)) continue;
    ++evaluated;
    const World& w = d.worlds.at(p.world);
    if (p.world != last_world) models.set_world(d.voxels.at(p.world)), last_world = p.world;
    const State goal = state_at<S>(p, p.segments());
    // 1 + 2: the generator pairs of this path, made as the model's training pairs were (its
    // re-sampling interval), so "the expert's next state" is what G was trained to predict.
    PairSet pairs;
    append_path_pairs(d.system, p, w, pair_options, o.seed, pairs);
    for (std::size_t k = 0; k < pairs.generator_size(); ++k) {
      State x, next;
      for (int i = 0; i < S::kStateDim; ++i) {
        x[i] = pairs.g_state[k * S::kStateDim + i];
        next[i] = pairs.g_target[k * S::kStateDim + i];
      }
      const State g = propose(x, goal);
      g_err.push_back(S::distance(g, next));
      stay_err.push_back(S::distance(x, next));
      g_step.push_back(S::distance(x, g));
      ++g_total;
      if (!is_valid<S>(g, w)) ++g_collide;
      const SteerEdge<S> to_g = cem_steer<S>(w, x, g, cem, rng);
      const SteerEdge<S> to_next = cem_steer<S>(w, x, next, cem, rng);
      // Relative miss: 0 = reached, 1 = no closer than where it started.
      const double dg = std::max(S::distance(x, g), 1e-12);
      const double dn = std::max(S::distance(x, next), 1e-12);
      g_hit.push_back(std::min(1.0, (to_g.valid ? to_g.distance : dg) / dg));
      next_hit.push_back(std::min(1.0, (to_next.valid ? to_next.distance : dn) / dn));
    }
    // 3: chains from the start.
    const int max_links = o.chain_factor * p.segments() + 10;
    State x = state_at<S>(p, 0);
    for (int i = 0;; ++i) {
      if (S::distance(x, goal) <= S::kGoalRadius) {
        ++chain_g_ok;
        break;
      }
      if (i == max_links) break;
      x = propose(x, goal);
    }
    x = state_at<S>(p, 0);
    double closest = S::distance(x, goal), cost = 0;
    bool ok = false, stuck = false;
    for (int i = 0; i < max_links && !ok; ++i) {
      State g = propose(x, goal);
      if (rng.uniform01() < planner.goal_bias) g = goal;
      const SteerEdge<S> e = cem_steer<S>(w, x, g, cem, rng);
      if (!e.valid) {
        stuck = true;
        chain_stuck_link.push_back(i);
        stuck_no_motion += e.status == SteerStatus::NoValidMotion;
        stuck_no_progress += e.status == SteerStatus::NoProgress;
        break;
      }
      x = e.end_state;
      cost += e.duration();
      closest = std::min(closest, S::distance(x, goal));
      ok = S::distance(x, goal) <= S::kGoalRadius;
    }
    chain_cem_ok += ok;
    chain_cem_stuck += stuck;
    chain_cem_closest.push_back(closest);
    if (ok) chain_cem_cost_ratio.push_back(cost / p.cost);
  }
  if (evaluated == 0)
    fail("--data", d.dir + " has no solved " + o.role + " paths" +
                       (o.split == "validation" ? " in the validation split" : ""));
  std::printf(
      "%s, model %s, %d %s%s paths (%d generator pairs, interval %g s), CEM settings of "
      "mpnet-%s%s%s, seed %llu, %.1f s\n",
      S::kName, o.model_dir.c_str(), evaluated, o.role.c_str(),
      o.split == "validation" ? " (validation split)" : "", g_total,
      pair_options.generator_interval, o.mode.c_str(), o.params.empty() ? "" : " with ",
      o.params.c_str(), static_cast<unsigned long long>(o.seed), clock.seconds());
  std::printf(
      "generator: distance to the expert's next state, median %.3f (next = current %.3f); "
      "step length median %.3f (expert %.3f); targets in collision or out of bounds %.1f %%\n",
      median(g_err), median(stay_err), median(g_step), median(stay_err),
      100.0 * g_collide / std::max(1, g_total));
  auto frac_below = [](const std::vector<double>& v, double t) {
    return 100.0 *
           static_cast<double>(
               std::count_if(v.begin(), v.end(), [t](double r) { return r <= t; })) /
           static_cast<double>(std::max<std::size_t>(1, v.size()));
  };
  std::printf(
      "steering (remaining distance / initial distance): to G's target median %.3f, "
      "<= 0.25 in %.1f %%; to the expert's next state median %.3f, <= 0.25 in %.1f %%\n",
      median(g_hit), frac_below(g_hit, 0.25), median(next_hit), frac_below(next_hit, 0.25));
  std::printf(
      "chains from the start (up to %d x the expert's segments + 10 links): G alone "
      "reaches the goal region in %d/%d; G + CEM in %d/%d (stuck %d, mean closest "
      "distance %.3f, goal radius %.2f, cost / expert's %.2f)\n",
      o.chain_factor, chain_g_ok, evaluated, chain_cem_ok, evaluated, chain_cem_stuck,
      mean(chain_cem_closest), S::kGoalRadius, mean(chain_cem_cost_ratio));
  if (chain_cem_stuck > 0)
    std::printf(
        "stuck chains: after %.1f links (median); %d with no valid motion, %d where staying put "
        "was CEM's best\n",
        median(chain_stuck_link), stuck_no_motion, stuck_no_progress);
}

void register_evaluate(CLI::App& app) {
  auto* c = app.add_subcommand(
      "evaluate", "Diagnose a trained model on held-out expert paths: generator, steering, chains");
  static EvaluateOptions o;
  c->add_option("--data", o.data_dir, "packed dataset folder (data/<system>)")->required();
  c->add_option("--model", o.model_dir, "model folder (default: the shipped models/<system>)");
  c->add_option("--role", o.role, "test or train paths")->capture_default_str();
  add_number(c, "--paths", o.paths, "at most this many paths", 1, 1e6)->capture_default_str();
  c->add_option("--split", o.split,
                "all, or validation: with --role train, only the paths training held out "
                "(what `mpcmpnet dagger` and training never use)")
      ->capture_default_str();
  c->add_option("--mode", o.mode, "CEM settings of mpnet-tree (tree) or mpnet-path (path)")
      ->capture_default_str();
  add_number(c, "--chain-factor", o.chain_factor, "chain length limit per expert segment", 1, 1000)
      ->capture_default_str();
  add_number(c, "--seed", o.seed, "random seed", 0, 9.2e18)->capture_default_str();
  c->add_option("--params", o.params,
                "the planner's parameters as JSON (as plan --params), e.g. '{\"n_t\":2}'");
  c->callback([] {
    if (o.role != "test" && o.role != "train") fail("--role", "must be test or train");
    if (o.split != "all" && o.split != "validation") fail("--split", "must be all or validation");
    if (o.split == "validation" && o.role != "train")
      fail("--split", "validation selects training-role paths: use it with --role train");
    if (o.paths < 1) fail("--paths", "must be at least 1");
    if (o.chain_factor < 1) fail("--chain-factor", "must be at least 1");
    const ExpertDataset d = load_expert_dataset(o.data_dir);
    // The settings the mode's planner would steer with on this system (--params on top).
    const SteerMode mode = parse_steer_mode(o.mode, "--mode");
    const MpnetSettings planner =
        learned_planner_settings(d.system, mode == SteerMode::Path ? "mpnet-path" : "mpnet-tree",
                                 parse_planner_params(o.params));
    o.model_dir = resolve_model_path(d.system, o.model_dir);
    set_torch_threads(1);
    NeuralModels models = NeuralModels::load(o.model_dir, d.system);
    visit_system(d.system, [&](auto s) { evaluate<decltype(s)>(d, models, o, planner); });
  });
}

const Registrar registrar(105, register_evaluate);

}  // namespace

}  // namespace mpcmpnet::cli
#endif
