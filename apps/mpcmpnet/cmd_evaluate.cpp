// mpcmpnet evaluate: where a trained model helps and where it fails, on expert paths
// (the measurements: nn/evaluate.hpp).
#ifdef MPCMPNET_HAVE_NN
#include <cstdio>
#include <string>

#include "commands.hpp"
#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/data/pairs.hpp"
#include "mpcmpnet/nn/dagger.hpp"
#include "mpcmpnet/nn/evaluate.hpp"
#include "mpcmpnet/nn/models.hpp"
#include "mpcmpnet/planners/mpnet.hpp"
#include "mpcmpnet/planning/planning.hpp"
#include "mpcmpnet/systems/registry.hpp"

namespace mpcmpnet::cli {

namespace {

struct CliOptions {
  std::string data_dir, model_dir, mode = "tree", split = "all";
  std::string params;  // the planner's --params (JSON): its CEM settings and goal bias
  EvaluateOptions eval;
};

void print(const ModelEvaluation& r, const ExpertDataset& d, const CliOptions& o, double radius) {
  std::printf(
      "%s, model %s, %d %s%s paths (%d generator pairs, interval %g s), CEM settings of "
      "mpnet-%s%s%s, seed %llu, %.1f s\n",
      d.system.c_str(), o.model_dir.c_str(), r.paths, o.eval.role.c_str(),
      o.eval.validation_only ? " (validation split)" : "", r.generator_pairs, r.generator_interval,
      o.mode.c_str(), o.params.empty() ? "" : " with ", o.params.c_str(),
      static_cast<unsigned long long>(o.eval.seed), r.seconds);
  std::printf(
      "generator: distance to the expert's next state, median %.3f (next = current %.3f); "
      "step length median %.3f (expert %.3f); targets in collision or out of bounds %.1f %%\n",
      r.g_error, r.stay_error, r.g_step, r.stay_error, r.g_invalid_percent);
  std::printf(
      "steering (remaining distance / initial distance): to G's target median %.3f, "
      "<= 0.25 in %.1f %%; to the expert's next state median %.3f, <= 0.25 in %.1f %%\n",
      r.to_g, r.to_g_within, r.to_next, r.to_next_within);
  std::printf(
      "discriminator: on %d path states, Spearman %.3f against the expert's time-to-go, "
      "relative error median %.3f; D(start) / expert cost mean %.3f\n",
      r.d_states, r.d_spearman, r.d_relative_error, r.d_start_ratio);
  std::printf(
      "chains from the start (up to %d x the expert's segments + 10 links): G alone "
      "reaches the goal region in %d/%d; G + CEM in %d/%d (stuck %d, mean closest "
      "distance %.3f, goal radius %.2f, cost / expert's %.2f)\n",
      o.eval.chain_factor, r.g_alone_reached, r.paths, r.reached, r.paths, r.stuck, r.mean_closest,
      radius, r.cost_ratio);
  if (r.controller)
    std::printf(
        "controller chains from the start: one sample a link reaches the goal region in %d/%d "
        "(mean closest distance %.3f); D's pick of %d samples in %d/%d (mean closest %.3f, "
        "cost / expert's %.2f)\n",
        r.c_reached, r.paths, r.c_mean_closest, r.controller_samples, r.cd_reached, r.paths,
        r.cd_mean_closest, r.cd_cost_ratio);
  if (r.stuck > 0)
    std::printf(
        "stuck chains: after %.1f links (median); %d with no valid motion, %d where staying put "
        "was CEM's best\n",
        r.stuck_link, r.stuck_no_motion, r.stuck_no_progress);
}

void register_evaluate(CLI::App& app) {
  auto* c = app.add_subcommand(
      "evaluate", "Diagnose a trained model on held-out expert paths: generator, steering, chains");
  static CliOptions o;
  c->add_option("--data", o.data_dir, "packed dataset folder (data/<system>)")->required();
  c->add_option("--model", o.model_dir, "model folder (default: the shipped models/<system>)");
  c->add_option("--role", o.eval.role, "test or train paths")->capture_default_str();
  add_number(c, "--paths", o.eval.paths, "at most this many paths", 1, 1e6)->capture_default_str();
  c->add_option("--split", o.split,
                "all, or validation: with --role train, only the paths training held out "
                "(what `mpcmpnet dagger` and training never use)")
      ->capture_default_str();
  c->add_option("--mode", o.mode, "CEM settings of mpnet-tree (tree) or mpnet-path (path)")
      ->capture_default_str();
  add_number(c, "--chain-factor", o.eval.chain_factor, "chain length limit per expert segment", 1,
             1000)
      ->capture_default_str();
  add_number(c, "--seed", o.eval.seed, "random seed", 0, 9.2e18)->capture_default_str();
  c->add_option("--params", o.params,
                "the planner's parameters as JSON (as plan --params), e.g. '{\"n_t\":2}'");
  c->callback([] {
    if (o.split != "all" && o.split != "validation") fail("--split", "must be all or validation");
    o.eval.validation_only = o.split == "validation";
    check_evaluate_options(o.eval);
    const ExpertDataset d = load_expert_dataset(o.data_dir);
    // The settings the mode's planner would steer with on this system (--params on top).
    const SteerMode mode = parse_steer_mode(o.mode, "--mode");
    const MpnetSettings planner =
        learned_planner_settings(d.system, mode == SteerMode::Path ? "mpnet-path" : "mpnet-tree",
                                 parse_planner_params(o.params));
    o.eval.goal_bias = planner.goal_bias;
    o.model_dir = resolve_model_path(d.system, o.model_dir);
    NeuralModels models = NeuralModels::load(o.model_dir, d.system);
    const PairOptions pairs = trained_generator_pair_options(models, d.system, o.model_dir);
    const ModelEvaluation r = evaluate_model(d, models, pairs, planner.cem, o.eval);
    const double radius = visit_system(d.system, [](auto s) { return decltype(s)::kGoalRadius; });
    print(r, d, o, radius);
  });
}

const Registrar registrar(105, register_evaluate);

}  // namespace

}  // namespace mpcmpnet::cli
#endif
