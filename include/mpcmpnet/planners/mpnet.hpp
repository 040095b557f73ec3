#pragma once
// MPC-MPNetPath and MPC-MPNetTree — Li, Miao, Qureshi, Yip, "MPC-MPNet: Model-Predictive
// Motion Planning Networks", IEEE RA-L 2021 (Alg. 2 and 3), with the stage-wise exploration
// of its discussion (docs/PLANNERS.md): for iterations ≤ N1 steer towards the generator's
// targets with CEM, for N1 < i ≤ N2 with random shooting, and after N2 explore like SST, so both
// planners find a solution whenever SST would, given time. Both grow one SST tree (witnesses,
// δ_near/δ_drain pruning, cost-from-root). The networks come in through LearnedSampler, so the
// planners compile without libtorch and are tested with stand-in samplers.
//
// The pieces (planners/mpnet/): settings.hpp (one struct per stage and post-step), search.hpp
// (the tree, the best solution, termination, the improvement), explore.hpp (stage 3),
// goal_steps.hpp (goal connection and polishing). The learned stages 1 and 2 are the loops below.
#include <algorithm>
#include <memory>
#include <utility>
#include <vector>

#include "mpcmpnet/core/thread_pool.hpp"
#include "mpcmpnet/planners/mpnet/controller.hpp"
#include "mpcmpnet/planners/mpnet/explore.hpp"
#include "mpcmpnet/planners/mpnet/goal_steps.hpp"
#include "mpcmpnet/planners/mpnet/search.hpp"
#include "mpcmpnet/planners/mpnet/settings.hpp"
#include "mpcmpnet/steer/batch.hpp"
#include "mpcmpnet/steer/cem.hpp"

namespace mpcmpnet {

// MPC-MPNetPath (Alg. 2). With use_discriminator = false and generator_samples = 1 this is the
// paper's "w/o D" ablation.
template <System S>
PlanResult solve_mpnet_path(const World& world, const typename S::State& start,
                            const typename S::State& goal, LearnedSampler<S>& sampler,
                            const Termination& term, std::uint64_t seed, MpnetSettings s,
                            ThreadPool* pool = nullptr) {
  using namespace mpnet_detail;
  using State = typename S::State;
  validate_cem_settings(s.cem, S::kStateDim, S::kControlDim, "mpnet-path");
  std::unique_ptr<ThreadPool> own_pool;
  pool = &pool_or_new(pool, s.threads, own_pool);
  if (!s.use_discriminator || !sampler.has_discriminator()) s.generator_samples = 1;
  s.generator_samples = std::max(1, s.generator_samples);
  Search<S> search(world, start, goal, term, s, seed);
  if (search.start_in_goal(start)) return search.finish(0);
  search.estimate_optimal_cost(sampler);
  Exploration<S> explore(s);
  GoalSteps<S> goals(s);
  SteerScratch<S> scratch;
  SteerEdge<S> e;
  std::vector<State> batch_x(s.generator_samples), batch_out(s.generator_samples);
  std::vector<double> scores(s.generator_samples);
  BatchSteer<S> steer(*pool);  // goal connection and polishing
  const bool controller = sampler.has_controller() && s.controller_share > 0;
  ControllerRollouts<S> rollouts;
  std::vector<SteerEdge<S>> rolled;
  std::vector<State> ends;
  std::vector<int> valid;
  std::vector<double> end_scores;
  int current = 0, advances = 0;
  bool stop = false;
  std::int64_t it = 0;
  auto jump = [&] {
    current = search.tree.best_near(S::sample_state(search.rng));
    advances = 0;
  };
  for (; !stop && !search.out_of_budget(it); ++it) {
    goals.connect(search, steer, it, stop);
    if (stop) break;
    const Stage stage = stage_of(it, s);
    if (stage == Stage::Explore) {
      explore.schedule(search, it);
      explore.batch(search, std::max(1, s.explore.batch), it, stop, *pool);
      continue;
    }
    State target;
    const bool to_goal = search.rng.uniform01() < s.goal_bias;
    if (!to_goal && stage == Stage::Cem && controller &&
        (s.controller_share >= 1 || search.rng.uniform01() < s.controller_share)) {
      // generator_samples rollouts of C from the current node; D picks the one whose end it
      // scores nearest the goal in time (without D: the first valid one).
      const int parent = search.tree.best_near(search.tree.node(current).x);
      std::fill(batch_x.begin(), batch_x.end(), search.tree.node(parent).x);
      if (s.controller_to_generator) sampler.sample(batch_x, goal, batch_out, search.rng.next());
      rollouts.run(
          sampler, world, batch_x, goal,
          s.controller_to_generator ? std::span<const State>(batch_out) : std::span<const State>(),
          search.rng.next(), *pool, rolled);
      ends.clear();
      valid.clear();
      for (int k = 0; k < static_cast<int>(rolled.size()); ++k)
        if (rolled[static_cast<std::size_t>(k)].valid) {
          valid.push_back(k);
          ends.push_back(rolled[static_cast<std::size_t>(k)].end_state);
        }
      if (valid.empty()) {
        jump();
        continue;
      }
      int pick = valid[0];
      if (valid.size() > 1 && s.generator_samples > 1) {
        end_scores.resize(valid.size());
        sampler.score(ends, goal, end_scores);
        pick = valid[static_cast<std::size_t>(
            std::min_element(end_scores.begin(), end_scores.end()) - end_scores.begin())];
      }
      const int id = search.offer(parent, rolled[static_cast<std::size_t>(pick)], it, stop);
      if (id < 0) {
        jump();
        continue;
      }
      current = id;
      if (++advances >= s.restart_after) jump();
      continue;
    }
    if (to_goal) {
      target = goal;
    } else {
      std::fill(batch_x.begin(), batch_x.end(), search.tree.node(current).x);
      sampler.sample(batch_x, goal, batch_out, search.rng.next());
      int pick = 0;
      if (s.generator_samples > 1) {
        sampler.score(batch_out, goal, scores);
        pick = static_cast<int>(std::min_element(scores.begin(), scores.end()) - scores.begin());
      }
      target = batch_out[pick];
    }
    if (!is_valid<S>(target, world)) {
      jump();
      continue;
    }
    const int parent = search.tree.best_near(search.tree.node(current).x);
    if (stage == Stage::Cem)
      cem_steer<S>(world, search.tree.node(parent).x, target, s.cem, search.rng, scratch, e, pool);
    else
      random_shooting<S>(world, search.tree.node(parent).x, target, s.cem, s.shooting_rollouts,
                         search.rng, scratch, e, pool);
    const int id = search.offer_through_goal(parent, e, it, stop);
    if (id < 0) {
      jump();
      continue;
    }
    current = id;
    if (++advances >= s.restart_after) jump();
  }
  goals.finish_first_solution(search, sampler, steer, it);
  return search.finish(it);
}

// MPC-MPNetTree (Alg. 3): NP random states → their BestNear nodes → one batched generator call
// → batched steering on all cores → the valid edges join the tree. The batch's start nodes are
// pinned so that pruning cannot delete a node another edge of the batch starts from.
template <System S>
PlanResult solve_mpnet_tree(const World& world, const typename S::State& start,
                            const typename S::State& goal, LearnedSampler<S>& sampler,
                            const Termination& term, std::uint64_t seed, MpnetSettings s,
                            ThreadPool* pool = nullptr) {
  using namespace mpnet_detail;
  using State = typename S::State;
  validate_cem_settings(s.cem, S::kStateDim, S::kControlDim, "mpnet-tree");
  const int np = std::max(1, s.batch);
  std::unique_ptr<ThreadPool> own_pool;
  pool = &pool_or_new(pool, s.threads, own_pool);
  BatchSteer<S> steer(*pool);
  Search<S> search(world, start, goal, term, s, seed);
  if (search.start_in_goal(start)) return search.finish(0);
  search.estimate_optimal_cost(sampler);
  Exploration<S> explore(s);
  GoalSteps<S> goals(s);
  std::vector<int> parents(np);
  std::vector<State> from(np), targets(np);
  std::vector<SteerEdge<S>> edges;
  const bool controller = sampler.has_controller() && s.controller_share > 0;
  ControllerRollouts<S> rollouts;
  // With a controller: which steer each pair takes, and the pairs of each kind.
  enum class Pair : char { Rollout, Generator, Goal };
  std::vector<Pair> kind(np);
  std::vector<int> roll_ids, cem_ids;
  std::vector<State> roll_from, roll_targets, cem_from, cem_targets, gen_from, gen_targets;
  std::vector<SteerEdge<S>> roll_edges, cem_edges;
  std::vector<const SteerEdge<S>*> edge_of(np);
  bool stop = false;
  std::int64_t it = 0;
  for (; !stop && !search.out_of_budget(it); ++it) {
    goals.connect(search, steer, it, stop);
    if (stop) break;
    const Stage stage = stage_of(it, s);
    if (stage == Stage::Explore) {
      explore.schedule(search, it);
      explore.batch(search, np, it, stop, *pool);
      continue;
    }
    const int greedy = std::min(np, s.greedy_parents);
    const int nearest_goal =
        greedy > 0 || s.goal_bias_nearest ? search.tree.nearest_active(goal) : -1;
    for (int i = 0; i < np; ++i) {
      parents[i] = i < greedy ? nearest_goal : search.tree.best_near(S::sample_state(search.rng));
      from[i] = search.tree.node(parents[i]).x;
    }
    if (stage == Stage::Cem && controller) {
      // Each pair: the goal (goal_bias), else C's rollout (controller_share), else CEM at G's
      // target; one sampler call per kind, the steers batched as without a controller.
      roll_ids.clear(), cem_ids.clear();
      roll_from.clear(), cem_from.clear(), gen_from.clear();
      for (int i = 0; i < np; ++i) {
        if (search.rng.uniform01() < s.goal_bias) {
          kind[i] = Pair::Goal;
          if (s.goal_bias_nearest) {
            parents[i] = nearest_goal;
            from[i] = search.tree.node(nearest_goal).x;
          }
        } else if (s.controller_share >= 1 || search.rng.uniform01() < s.controller_share) {
          kind[i] = Pair::Rollout;
          roll_ids.push_back(i);
          roll_from.push_back(from[i]);
        } else {
          kind[i] = Pair::Generator;
          gen_from.push_back(from[i]);
        }
      }
      if (!roll_ids.empty()) {
        roll_targets.resize(roll_from.size());
        if (s.controller_to_generator)
          sampler.sample(roll_from, goal, roll_targets, search.rng.next());
        rollouts.run(sampler, world, roll_from, goal,
                     s.controller_to_generator ? std::span<const State>(roll_targets)
                                               : std::span<const State>(),
                     search.rng.next(), *pool, roll_edges);
      }
      gen_targets.resize(gen_from.size());
      if (!gen_from.empty()) sampler.sample(gen_from, goal, gen_targets, search.rng.next());
      cem_targets.clear();
      for (int i = 0, g = 0; i < np; ++i) {
        if (kind[i] == Pair::Rollout) continue;
        cem_ids.push_back(i);
        cem_from.push_back(from[i]);
        cem_targets.push_back(kind[i] == Pair::Goal ? goal : gen_targets[g++]);
      }
      if (!cem_ids.empty())
        steer.cem(world, cem_from, cem_targets, s.cem, search.rng.next(), cem_edges);
      for (std::size_t k = 0; k < roll_ids.size(); ++k) edge_of[roll_ids[k]] = &roll_edges[k];
      for (std::size_t k = 0; k < cem_ids.size(); ++k) edge_of[cem_ids[k]] = &cem_edges[k];
      for (int p : parents) search.tree.pin(p);
      for (int i = 0; i < np && !stop; ++i)
        search.offer_through_goal(parents[i], *edge_of[i], it, stop);
      for (int p : parents) search.tree.unpin(p);
      continue;
    }
    sampler.sample(from, goal, targets, search.rng.next());
    for (int i = 0; i < np; ++i)
      if (search.rng.uniform01() < s.goal_bias) {
        targets[i] = goal;
        if (s.goal_bias_nearest) {
          parents[i] = nearest_goal;
          from[i] = search.tree.node(nearest_goal).x;
        }
      }
    const std::uint64_t steer_seed = search.rng.next();
    if (stage == Stage::Cem)
      steer.cem(world, from, targets, s.cem, steer_seed, edges);
    else
      steer.shoot(world, from, targets, s.cem, s.shooting_rollouts, steer_seed, edges);
    for (int p : parents) search.tree.pin(p);
    for (int i = 0; i < np && !stop; ++i) search.offer_through_goal(parents[i], edges[i], it, stop);
    for (int p : parents) search.tree.unpin(p);
  }
  goals.finish_first_solution(search, sampler, steer, it);
  return search.finish(it);
}

}  // namespace mpcmpnet
