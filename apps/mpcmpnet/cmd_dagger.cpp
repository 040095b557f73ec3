// mpcmpnet dagger: generator pairs from the states G + CEM chains reach (nn/dagger.hpp).
#ifdef MPCMPNET_HAVE_NN
#include <cstdio>
#include <string>

#include "commands.hpp"
#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/core/timer.hpp"
#include "mpcmpnet/nn/dagger.hpp"
#include "mpcmpnet/planners/mpnet.hpp"
#include "mpcmpnet/planning/planning.hpp"

namespace mpcmpnet::cli {

namespace {

void register_dagger(CLI::App& app) {
  auto* c = app.add_subcommand(
      "dagger", "Aggregate generator pairs: label the states G + CEM chains reach with the expert");
  static std::string data_dir, model_dir, out_dir, mode = "tree", params, shard,
                                                   label = "lookahead";
  static DaggerOptions o;
  c->add_option("--data", data_dir, "packed dataset folder (data/<system>)")->required();
  c->add_option("--model", model_dir, "model that makes the chains (default: models/<system>)");
  c->add_option("--out", out_dir, "folder to write the pairs to")->required();
  add_number(c, "--paths", o.paths, "at most this many training paths (0 = all)", 0, 1e9)
      ->capture_default_str();
  add_number(c, "--chains", o.chains_per_path, "chains from each path's start", 1, 1000)
      ->capture_default_str();
  add_number(c, "--chain-factor", o.chain_factor, "links per chain: factor × segments + 10", 1,
             1000)
      ->capture_default_str();
  add_number(c, "--max-offset", o.max_offset,
             "no label for states farther than this from their path (< 0: no limit)", -1, 1e9)
      ->capture_default_str();
  c->add_option("--mode", mode, "CEM settings and goal bias of mpnet-tree (tree) or mpnet-path")
      ->capture_default_str();
  c->add_option("--params", params, "the planner's parameters as JSON (as plan --params)");
  c->add_option("--label", label,
                "lookahead: the path's state one generator interval past the nearest point; "
                "next-waypoint: the next of the pairs' fixed waypoints")
      ->capture_default_str();
  c->add_option("--shard", shard, "k/K: every K-th path from the k-th (0 <= k < K)");
  add_number(c, "--seed", o.seed, "random seed", 0, 9.2e18)->capture_default_str();
  c->callback([] {
    if (!shard.empty()) parse_shard(shard, o.shard, o.shards);
    if (label != "lookahead" && label != "next-waypoint")
      fail("--label", "must be lookahead or next-waypoint (got '" + label + "')");
    o.label = label == "lookahead" ? DaggerLabel::kLookahead : DaggerLabel::kNextWaypoint;
    const Stopwatch clock;
    const ExpertDataset d = load_expert_dataset(data_dir);
    const SteerMode m = parse_steer_mode(mode, "--mode");
    const std::string planner = m == SteerMode::Path ? "mpnet-path" : "mpnet-tree";
    const MpnetSettings settings =
        learned_planner_settings(d.system, planner, parse_planner_params(params));
    o.goal_bias = settings.goal_bias;
    model_dir = resolve_model_path(d.system, model_dir);
    NeuralModels models = NeuralModels::load(model_dir, d.system);
    const PairOptions pairs = trained_generator_pair_options(models, d.system, model_dir);
    const DaggerResult r = aggregate_generator_pairs(d, models, pairs, settings.cem, o);
    if (r.paths == 0)
      fail("--data", data_dir + " has no training paths outside the validation split");
    const Json meta = {{"command", command_line},
                       {"dataset", {{"dir", data_dir}, {"hash", d.hash_hex()}}},
                       {"model", model_dir},
                       {"mode", mode},
                       {"params", params},
                       {"seed", o.seed},
                       // Training checks that it holds out the same paths (nn/dagger.hpp).
                       {"split", {{"val_fraction", pairs.val_fraction}, {"seed", pairs.seed}}},
                       {"shard", std::to_string(o.shard) + "/" + std::to_string(o.shards)},
                       {"options",
                        {{"label", label},
                         {"chains_per_path", o.chains_per_path},
                         {"chain_factor", o.chain_factor},
                         {"max_offset", o.max_offset},
                         {"goal_bias", o.goal_bias},
                         {"generator_interval", pairs.generator_interval}}},
                       {"seconds", clock.seconds()}};
    write_generator_pairs(out_dir, d.system, r, meta);
    std::printf(
        "%s: %d paths, %d chains, %d links: %zu pairs (%d far from their path), chains reached "
        "the goal %d, stuck %d; median offset %.3f; %.1f s\nwrote %s\n",
        d.system.c_str(), r.paths, r.chains, r.links, r.pairs.generator_size(), r.far,
        r.reached_goal, r.stuck, r.median_offset, clock.seconds(), out_dir.c_str());
  });
}

const Registrar registrar(107, register_dagger);

}  // namespace

}  // namespace mpcmpnet::cli
#endif
