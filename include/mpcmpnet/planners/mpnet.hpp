#pragma once
// MPC-MPNetPath and MPC-MPNetTree — Li, Miao, Qureshi, Yip, "MPC-MPNet: Model-Predictive
// Motion Planning Networks", IEEE RA-L 2021 (Alg. 2 and 3), with the stage-wise exploration
// of its discussion (docs/PLANNERS.md): for iterations ≤ N1 steer towards the generator's
// targets with CEM, for N1 < i ≤ N2 with random shooting, and after N2 explore like SST, so both
// planners find a solution whenever SST would, given time. Both grow one SST tree (witnesses,
// δ_near/δ_drain pruning, cost-from-root). The networks come in through LearnedSampler, so the
// planners compile without libtorch and are tested with stand-in samplers.
#include <algorithm>
#include <cmath>
#include <memory>
#include <span>
#include <utility>
#include <vector>

#include "mpcmpnet/core/thread_pool.hpp"
#include "mpcmpnet/core/timer.hpp"
#include "mpcmpnet/planners/planner.hpp"
#include "mpcmpnet/planners/sst.hpp"
#include "mpcmpnet/planners/tree.hpp"
#include "mpcmpnet/propagate/propagate_lanes.hpp"
#include "mpcmpnet/steer/batch.hpp"
#include "mpcmpnet/steer/cem.hpp"
#include "mpcmpnet/steer/settings.hpp"

namespace mpcmpnet {

// What the planners need from the generator G and the discriminator D (one world, set by the
// owner before planning). Calls are batched: one virtual call per batch, never per step.
template <System S>
class LearnedSampler {
 public:
  using State = typename S::State;
  virtual ~LearnedSampler() = default;
  // out[i] = G(x[i], goal), one dropout sample each; deterministic in `seed`.
  virtual void sample(std::span<const State> x, const State& goal, std::span<State> out,
                      std::uint64_t seed) = 0;
  // out[i] = D(x[i], goal): predicted time-to-go in seconds.
  virtual void score(std::span<const State> x, const State& goal, std::span<double> out) = 0;
  virtual bool has_discriminator() const { return true; }
};

struct MpnetSettings {
  CemSettings cem;  // steering (cem_defaults: Path or Tree column)
  double delta_near = 0.1;
  double delta_drain = 0.05;
  double goal_bias = 0.05;    // probability that the target is the goal itself
  int generator_samples = 5;  // Path: samples scored by D (1 = no discriminator)
  bool use_discriminator = true;
  int restart_after = 100;  // Path: jump after this many advances in a row
  int batch = 1;            // Tree: NP pairs per iteration
  // Tree: how many of the NP parents per batch are the active node nearest the goal (greedy,
  // like MPNetPath's chain) instead of BestNear of a random state (paper Alg. 3: none).
  int greedy_parents = 0;
  // Tree: a pair whose target is the goal (goal_bias) starts from the active node nearest the
  // goal instead of BestNear of a random state. Steering at a goal across the world seldom gets
  // there; from the tree's front it can (docs/PLANNERS.md).
  bool goal_bias_nearest = false;
  // Stage-wise exploration (iteration counts; Tree iterations are batches).
  std::int64_t stage1_iterations = 0;  // CEM towards G targets while it ≤ N1
  std::int64_t stage2_iterations = 0;  // random shooting towards G targets while it ≤ N2
  int shooting_rollouts = 32;          // rollouts per random-shooting steer
  SstSettings exploration;             // stage 3: SST-like random controls
  // Stages 1 and 2: an edge that passes through the goal region is first offered ended at its
  // first state there (as stage 3's goal_check_steps). CEM minimises the distance to its target
  // at the edge's end only, and a target near the goal can lie beyond the goal region. Off by
  // default: on the validation split, paths 0.3–3 % cheaper, each batch 6–8 % slower
  // (docs/PLANNERS.md).
  bool steer_goal_check_steps = false;
  // Path: stage-3 SST iterations per batch, run on the pool (one iteration count each batch, as
  // the Tree's NP). The Tree explores `batch` per batch.
  int explore_batch = 8;
  // Stage 3, SST*-style: every this many iterations (batches for the Tree) both radii shrink by
  // explore_shrink, so a tree that SST's pruning keeps too sparse for a narrow passage becomes
  // RRT-like over time (0 = fixed radii).
  std::int64_t explore_shrink_every = 0;
  // Stage 3: when this many iterations in a row (batches, as above) add no node to the tree,
  // both radii shrink by explore_shrink too (0 = never). With fixed radii a tree boxed in next
  // to an obstacle, whose every new state falls in a witness cell held by a cheaper node, never
  // grows again; shrinking its cells lets it out (docs/PLANNERS.md).
  std::int64_t explore_shrink_stalled = 0;
  double explore_shrink = 0.5;
  // Stage 3: every this many iterations (batches for the Tree), one is a stage-1 iteration
  // instead (CEM towards G's targets), so the learned sampler keeps working from the nodes that
  // exploration adds (0 = never: the stages run strictly in turn, as in the paper's
  // discussion).
  std::int64_t explore_learned_every = 0;
  // Steering threads (0 = all cores): Tree, the pairs of a batch; Path, the rollouts of its one
  // steer. Results do not depend on it.
  int threads = 0;
  // Goal steering, for goal connection and polishing (below): CEM at the goal region, from the
  // planner's CEM settings but with S's metric as the loss and a rollout ending as it enters the
  // region, these many samples and segments, and segments of at most goal_steer_t_max seconds.
  // The edge is cut where it first enters the region.
  int goal_steer_samples = 8;
  int goal_steer_segments = 2;
  double goal_steer_t_max = 1.0;
  // Goal connection: a node added within goal_connect_radius (S::distance) of the goal is
  // steered at the goal region at the next iteration, newest first, up to goal_connect_batch
  // a time (0 = off). A learned or random edge that ends near the goal seldom ends in it; one
  // steer from there often does (docs/PLANNERS.md).
  double goal_connect_radius = 0;
  int goal_connect_batch = 8;
  // Polishing, first-solution mode only: once a solution is found, of the polish_candidates
  // alive nodes nearest the goal the polish_nodes of least cost + D's time-to-go (without D:
  // the nearest) are steered at the goal region, and the cheapest plan found is returned. The
  // first solution's time is then the end of polishing (0 = off).
  int polish_nodes = 0;
  int polish_candidates = 256;
  // Improvement, first-solution mode only: a first solution that costs more than improve_ratio ×
  // D's time-to-go from the start to the goal (the discriminator's estimate of the optimal
  // cost) is not returned yet. The search goes on as in anytime mode until a solution within the
  // ratio is found or for improve_iterations more iterations (batches for the Tree), and
  // polishing follows (0 = off; needs D). D's estimate tells a detour from a hard problem, so the
  // time goes to the solutions worth it. An iteration budget keeps plans reproducible.
  double improve_ratio = 0;
  std::int64_t improve_iterations = 2000;
};

// The mechanism defaults, the same rules on every system. What a system's measurements changed
// is preset data (planners/presets.hpp: mpnet_defaults, models/presets/<system>.json).
template <System S>
MpnetSettings mpnet_mechanism_defaults(SteerMode mode) {
  MpnetSettings m;
  const bool path = mode == SteerMode::Path;
  // CEM's control Gaussian: centred on the control box, half its width.
  m.cem.mu_u.resize(S::kControlDim);
  m.cem.sigma_u.resize(S::kControlDim);
  for (int i = 0; i < S::kControlDim; ++i) {
    m.cem.mu_u[i] = 0.5 * (S::kControlLo[i] + S::kControlHi[i]);
    m.cem.sigma_u[i] = 0.5 * (S::kControlHi[i] - S::kControlLo[i]);
  }
  m.cem.loss = LossKind::Metric;
  // The Tree steers a batch of pairs per iteration; MP-Path scores G's samples with D.
  m.batch = path ? 1 : 16;
  m.generator_samples = path ? 5 : 1;
  m.stage1_iterations = path ? 3000 : 300;
  m.stage2_iterations = path ? 6000 : 600;
  // Stage 3 ends an edge at its first state in the goal region (SST keeps the end-state test).
  m.exploration.goal_check_steps = true;
  // A tree that stage 3 cannot grow shrinks its cells rather than stall for good.
  m.explore_shrink_stalled = 1000;
  // Goal connection from nodes within twice the goal radius.
  m.goal_connect_radius = 2 * S::kGoalRadius;
  return m;
}

namespace mpnet_detail {

// If the valid edge e passes through the goal region, `cut` becomes e ended at its first state
// there and the result is true; otherwise cut is left alone. The segments are replayed with the
// one propagation loop (propagate_until), so the states are those the steering produced.
template <System S>
bool end_edge_at_goal(const SteerEdge<S>& e, const typename S::State& goal, const World& world,
                      SteerEdge<S>& cut) {
  if (!e.valid) return false;
  typename S::State x = e.start;
  for (std::size_t k = 0; k < e.segments.size(); ++k) {
    bool reached = false;
    const int n = propagate_until<S>(
        x, e.segments[k].control, e.segments[k].steps, world,
        [&](const typename S::State& y) { return in_goal_region<S>(y, goal); }, reached);
    if (!reached) {
      x = e.segments[k].state;
      continue;
    }
    cut = e;  // reuses cut's storage
    cut.segments.resize(k + 1);
    SteerSegment<S>& seg = cut.segments[k];
    seg.steps = n;
    seg.duration = n * S::kDt;
    seg.state = x;
    cut.end_state = x;
    return true;
  }
  return false;
}

// CEM at the goal region (MpnetSettings' goal_steer_*): S's metric as the loss, rollouts that
// end on entering the region.
template <System S>
CemSettings goal_steer_settings(const MpnetSettings& s) {
  CemSettings c = s.cem;
  c.n_sample = s.goal_steer_samples;
  c.n_elite = std::min(c.n_elite, c.n_sample);
  c.n_t = s.goal_steer_segments;
  c.t_max = s.goal_steer_t_max;
  c.mu_t = std::min(c.mu_t, c.t_max);
  c.loss = LossKind::Metric;
  c.weights.clear();
  c.converge_r = S::kGoalRadius;
  return c;
}

// The caller's pool, else a new one of `threads` threads (0 = all cores) owned by `own`.
inline ThreadPool& pool_or_new(ThreadPool* pool, int threads, std::unique_ptr<ThreadPool>& own) {
  if (pool) return *pool;
  own = std::make_unique<ThreadPool>(threads);
  return *own;
}

enum class Stage { Cem, Shooting, Explore };

inline Stage stage_of(std::int64_t it, const MpnetSettings& s) {
  if (it < s.stage1_iterations) return Stage::Cem;
  if (it < s.stage2_iterations) return Stage::Shooting;
  const std::int64_t every = s.explore_learned_every;
  const std::int64_t k = it - std::max(s.stage1_iterations, s.stage2_iterations);
  if (every > 0 && k % every == every - 1) return Stage::Cem;
  return Stage::Explore;
}

// Shared bookkeeping of both planners: tree, best solution, termination.
template <System S>
struct Search {
  using State = typename S::State;
  const World& world;
  const State goal;
  const Termination& term;
  const MpnetSettings& settings;
  Rng rng;
  SstTree<S> tree;
  PlanResult result;
  Stopwatch clock;
  double best_cost = std::numeric_limits<double>::infinity();
  std::vector<EdgeSegment<S>> edge;
  SteerEdge<S> cut_;                // offer_through_goal's and steer_at_goal's
  std::vector<int> connect_queue_;  // goal connection: nodes added near the goal
  std::vector<int> goal_ids_;
  std::vector<State> goal_from_, goal_to_;
  std::vector<SteerEdge<S>> goal_edges_;
  SstSettings explore;
  CemSettings goal_steer_;  // goal_steer_settings(settings)
  struct Explored {
    State sample;
    EdgeSegment<S> seg;  // seg.end: the propagated state
    int parent = -1;
    bool valid = false;
    double cost = 0;  // the parent's cost plus the edge's duration, when valid
    typename SstTree<S>::WitnessQuery witness;  // of seg.end, when valid
  };
  std::vector<Explored> batch_;      // explore_batch's
  std::int64_t grew_at_ = -1;        // stage 3: the last iteration that added a node
  std::int64_t next_shrink_ = -1;    // stage 3: the iteration of explore_shrink_every's next shrink
  double improve_bound_ = 0;         // improve_ratio × D(start, goal); 0 = no improvement
  std::int64_t improve_until_ = -1;  // the improvement's last iteration + 1, once started

  Search(const World& w, const State& start, const State& g, const Termination& t,
         const MpnetSettings& s, std::uint64_t seed)
      : world(w),
        goal(g),
        term(t),
        settings(s),
        rng(seed),
        tree(s.delta_near, s.delta_drain, S::kDt),
        explore(resolve_sst_settings<S>(s.exploration)),
        goal_steer_(goal_steer_settings<S>(s)) {
    tree.reset(start);
    if (s.goal_connect_radius > 0 && S::distance(start, g) < s.goal_connect_radius)
      connect_queue_.push_back(0);  // the root, as if just added
  }

  // A start already in the goal region: the empty plan, recorded as the solution.
  bool start_in_goal(const State& start) {
    if (!in_goal_region<S>(start, goal)) return false;
    record_solution(result, term, 0.0, clock.seconds(), 0);
    return true;
  }

  bool out_of_budget(std::int64_t it) const {
    const double now = clock.seconds();
    return (term.max_iterations > 0 && it >= term.max_iterations) || now >= term.time_limit_s ||
           (improve_until_ >= 0 && it >= improve_until_) ||
           (term.stop_requested && term.stop_requested());
  }

  // improve_ratio's bound, from the discriminator's estimate of the optimal cost (one call).
  void estimate_optimal_cost(LearnedSampler<S>& sampler) {
    if (settings.improve_ratio <= 0 || settings.improve_iterations <= 0 ||
        !term.stop_at_first_solution || !scores_with_d(sampler))
      return;
    const State start = tree.node(0).x;
    double h = 0;
    sampler.score(std::span<const State>(&start, 1), goal, std::span<double>(&h, 1));
    if (std::isfinite(h) && h > 0) improve_bound_ = settings.improve_ratio * h;
  }

  // D ranks and estimates (the settings may leave it out: the "w/o D" ablation).
  bool scores_with_d(const LearnedSampler<S>& sampler) const {
    return settings.use_discriminator && sampler.has_discriminator();
  }

  // Whether first-solution mode stops at a solution of `cost` (anytime mode never sets
  // improve_bound_). The first solution above improve_bound_ starts the improvement instead;
  // while it runs, a solution within the bound stops the search, and out_of_budget its deadline.
  bool stops_at(double cost, std::int64_t it) {
    if (improve_bound_ <= 0 || cost <= improve_bound_) return true;
    if (improve_until_ < 0) improve_until_ = it + 1 + settings.improve_iterations;
    return false;
  }

  // Offers an edge from `parent`; returns the new node (−1 = rejected) and records solutions.
  // `stop` is set when the termination asks to stop.
  int offer(int parent, const SteerEdge<S>& e, std::int64_t it, bool& stop) {
    if (!e.valid) return -1;
    const double cost = tree.node(parent).cost + e.duration();
    if (!(cost < best_cost)) return -1;
    edge.clear();
    append_segments(e, it, edge);
    return accept(parent, e.end_state, cost, it, stop);
  }

  // The steered edge's segments, marked with the stage of iteration `it` (the goal steers of
  // goal connection and polishing take the stage they run in).
  void append_segments(const SteerEdge<S>& e, std::int64_t it,
                       std::vector<EdgeSegment<S>>& out) const {
    const Stage stage = stage_of(it, settings);
    const SegmentStage tag = stage == Stage::Cem        ? SegmentStage::kCem
                             : stage == Stage::Shooting ? SegmentStage::kShooting
                                                        : SegmentStage::kSearch;
    for (const auto& s : e.segments) out.push_back({s.control, s.steps, s.state, tag});
  }

  // The plan `path` (segments from the root) of cost `cost` becomes the best solution.
  void record(std::span<const EdgeSegment<S>> path, double cost, std::int64_t it, bool& stop) {
    best_cost = cost;
    result.segments = to_plan_segments<S>(path, S::kDt);
    if (result.cost_history.empty()) result.first_solution_stage_time = stage_time<S>(path);
    if (record_solution(result, term, cost, clock.seconds(), it) && stops_at(cost, it)) stop = true;
  }

  // offer(), but an edge that passes through the goal region is first offered ended at its
  // first state there (steer_goal_check_steps). If SST's witness rule rejects that state (a
  // cheaper node just outside the region holds its cell), the whole edge is offered.
  int offer_through_goal(int parent, const SteerEdge<S>& e, std::int64_t it, bool& stop) {
    if (settings.steer_goal_check_steps && end_edge_at_goal<S>(e, goal, world, cut_)) {
      const int id = offer(parent, cut_, it, stop);
      if (id >= 0) return id;
    }
    return offer(parent, e, it, stop);
  }

  // `witness`: the witness search already run for x (stage 3's batches), else null.
  int accept(int parent, const State& x, double cost, std::int64_t it, bool& stop,
             const typename SstTree<S>::WitnessQuery* witness = nullptr) {
    const int id = witness ? tree.add_if_better(parent, x, cost, edge, *witness)
                           : tree.add_if_better(parent, x, cost, edge);
    if (id >= 0 && in_goal_region<S>(x, goal)) {
      record(tree.path_to(id), cost, it, stop);
    } else if (id >= 0 && settings.goal_connect_radius > 0 &&
               S::distance(x, goal) < settings.goal_connect_radius) {
      connect_queue_.push_back(id);
    }
    return id;
  }

  // Steers from the nodes `from_ids` at the goal region (goal_steer_settings) and offers every
  // edge that gets there at a lower cost than the best. A cheaper solution whose end state
  // SST's witness rule rejects (a cheaper node nearby holds its cell) is still recorded, with
  // no tree node. The nodes are pinned meanwhile.
  void steer_at_goal(std::span<const int> from_ids, BatchSteer<S>& steer, std::int64_t it,
                     bool& stop) {
    goal_from_.clear();
    for (int id : from_ids) goal_from_.push_back(tree.node(id).x);
    goal_to_.assign(goal_from_.size(), goal);
    steer.cem(world, goal_from_, goal_to_, goal_steer_, rng.next(), goal_edges_);
    for (int p : from_ids) tree.pin(p);
    for (std::size_t i = 0; i < from_ids.size() && !stop; ++i) {
      if (!end_edge_at_goal<S>(goal_edges_[i], goal, world, cut_)) continue;
      const int parent = from_ids[i];
      const double cost = tree.node(parent).cost + cut_.duration();
      if (!(cost < best_cost)) continue;
      if (offer(parent, cut_, it, stop) >= 0) continue;
      std::vector<EdgeSegment<S>> path = tree.path_to(parent);
      append_segments(cut_, it, path);
      record(path, cost, it, stop);
    }
    for (int p : from_ids) tree.unpin(p);
  }

  // Goal connection (goal_connect_radius): the newest queued nodes that are still alive and
  // cheaper than the best solution, up to goal_connect_batch.
  void connect_to_goal(BatchSteer<S>& steer, std::int64_t it, bool& stop) {
    goal_ids_.clear();
    while (!connect_queue_.empty() &&
           static_cast<int>(goal_ids_.size()) < settings.goal_connect_batch) {
      const int id = connect_queue_.back();
      connect_queue_.pop_back();
      if (tree.node(id).alive && tree.node(id).cost < best_cost) goal_ids_.push_back(id);
    }
    if (!goal_ids_.empty()) steer_at_goal(goal_ids_, steer, it, stop);
  }

  // After the search loop: polishing (polish_nodes) in first-solution mode, not past the time
  // limit (it may overrun it by one batched steer). The plan returned is the polished or
  // improved (improve_ratio) one, so its time is the first solution's.
  void finish_first_solution(LearnedSampler<S>& sampler, BatchSteer<S>& steer, std::int64_t it) {
    const bool polishing = result.solved && settings.polish_nodes > 0 &&
                           term.stop_at_first_solution && clock.seconds() < term.time_limit_s;
    if (polishing) polish(sampler, steer, it);
    if (polishing || (result.solved && improve_until_ >= 0)) report_as_first_solution();
  }

  // Steers the polish_nodes best candidates at the goal region.
  void polish(LearnedSampler<S>& sampler, BatchSteer<S>& steer, std::int64_t it) {
    // (distance to the goal, id) of every candidate; ties go to the lower id.
    std::vector<std::pair<double, int>> ranked;
    for (int id = 0; id < static_cast<int>(tree.created_count()); ++id) {
      const auto& n = tree.node(id);
      if (n.alive && n.cost < best_cost && !in_goal_region<S>(n.x, goal))
        ranked.emplace_back(S::distance(n.x, goal), id);
    }
    const auto keep_least = [&](int n) {
      if (static_cast<int>(ranked.size()) <= n) return;
      std::nth_element(ranked.begin(), ranked.begin() + n, ranked.end());
      ranked.resize(static_cast<std::size_t>(n));
    };
    // The candidates nearest the goal, then the polish_nodes of least cost + D's time-to-go.
    keep_least(std::max(settings.polish_candidates, settings.polish_nodes));
    if (scores_with_d(sampler) && !ranked.empty()) {
      goal_from_.clear();
      for (const auto& r : ranked) goal_from_.push_back(tree.node(r.second).x);
      std::vector<double> h(ranked.size());
      sampler.score(goal_from_, goal, h);
      for (std::size_t i = 0; i < ranked.size(); ++i)
        ranked[i].first = tree.node(ranked[i].second).cost + h[i];
      std::sort(ranked.begin(), ranked.end());
      ranked.resize(std::min(ranked.size(), static_cast<std::size_t>(settings.polish_nodes)));
    } else {
      keep_least(settings.polish_nodes);
    }
    goal_ids_.clear();
    for (const auto& r : ranked) goal_ids_.push_back(r.second);
    bool stop = false;
    if (!goal_ids_.empty()) steer_at_goal(goal_ids_, steer, it, stop);
  }

  // First-solution mode returns one plan: the time to it is now.
  void report_as_first_solution() {
    result.first_solution_time_s = clock.seconds();
    if (result.threshold_time_s >= 0)
      result.threshold_time_s = std::max(result.threshold_time_s, result.first_solution_time_s);
  }

  // Called once per stage-3 iteration: the SST*-style radius schedule, and the shrink of a
  // stalled tree (no node added in explore_shrink_stalled iterations).
  void explore_schedule(std::int64_t it) {
    // At stage-3 start + every, + 2 every, …; `>=` since explore_learned_every's iterations
    // do not call this.
    const std::int64_t every = settings.explore_shrink_every;
    bool shrink = false;
    if (every > 0) {
      if (next_shrink_ < 0)
        next_shrink_ = std::max(settings.stage1_iterations, settings.stage2_iterations) + every;
      if (it >= next_shrink_) {
        shrink = true;
        next_shrink_ += every;
      }
    }
    if (grew_at_ < 0) grew_at_ = it;
    const std::int64_t stalled = settings.explore_shrink_stalled;
    if (stalled > 0 && it - grew_at_ >= stalled) {
      shrink = true;
      grew_at_ = it;  // the next shrink after another stalled stretch
    }
    if (shrink)
      tree.set_radii(tree.delta_near() * settings.explore_shrink,
                     tree.delta_drain() * settings.explore_shrink);
  }

  // `n` SST iterations of stage 3 (MP-Path: explore_batch; the Tree: NP): states,
  // controls and durations drawn in order, then the BestNear queries and propagations on the
  // pool's threads (the tree is only read meanwhile), then the edges offered in order with
  // their parents pinned. Each query sees the tree as it was before the batch, as the learned
  // stages' pairs do. Results do not depend on the number of threads.
  void explore_batch(int n, std::int64_t it, bool& stop, ThreadPool& pool) {
    batch_.resize(static_cast<std::size_t>(n));
    for (auto& b : batch_) {
      b.sample = sample_sst_target<S>(rng, goal, explore.goal_bias);
      b.seg.control = sample_control<S>(rng);
      b.seg.steps = static_cast<int>(rng.uniform_int(explore.min_steps, explore.max_steps));
    }
    // The witness search too, unless branch and bound will drop the edge anyway.
    const auto witness = [&](Explored& b) {
      if (!b.valid) return;
      b.cost = tree.node(b.parent).cost + b.seg.steps * S::kDt;
      if (b.cost < best_cost) b.witness = tree.find_witness(b.seg.end);
    };
    if constexpr (HasLaneStep<S> && HasGoalLanes<S>) {
      // Four propagations per register (propagate_lanes: the same states as one at a time).
      constexpr int L = simd::kLanes;
      pool.parallel_for((batch_.size() + L - 1) / L, [&](std::size_t g, int) {
        const int k0 = static_cast<int>(g) * L, k1 = std::min(n, k0 + L);
        LaneEdge<S> lanes[L];
        for (int k = k0; k < k1; ++k) {
          Explored& b = batch_[static_cast<std::size_t>(k)];
          b.parent = tree.best_near(b.sample);
          lanes[k - k0] = {tree.node(b.parent).x, b.seg.control, b.seg.steps, false};
        }
        propagate_lanes<S>(std::span<LaneEdge<S>>(lanes, static_cast<std::size_t>(k1 - k0)), world,
                           explore.goal_check_steps ? &goal : nullptr);
        for (int k = k0; k < k1; ++k) {
          Explored& b = batch_[static_cast<std::size_t>(k)];
          const LaneEdge<S>& e = lanes[k - k0];
          b.valid = e.steps == b.seg.steps || e.reached;  // propagate_sst_edge's rule
          b.seg.steps = e.steps;
          b.seg.end = e.x;
          witness(b);
        }
      });
    } else {
      pool.parallel_for(batch_.size(), [&](std::size_t k, int) {
        Explored& b = batch_[k];
        b.parent = tree.best_near(b.sample);
        b.seg.end = tree.node(b.parent).x;
        b.valid = propagate_sst_edge<S>(b.seg.end, b.seg.control, b.seg.steps, world, goal,
                                        explore.goal_check_steps);
        witness(b);
      });
    }
    for (const auto& b : batch_) tree.pin(b.parent);
    for (const auto& b : batch_) {
      if (stop) break;
      if (!b.valid || !(b.cost < best_cost)) continue;
      edge.assign(1, b.seg);
      if (accept(b.parent, b.seg.end, b.cost, it, stop, &b.witness) >= 0) grew_at_ = it;
    }
    for (const auto& b : batch_) tree.unpin(b.parent);
  }

  PlanResult finish(std::int64_t iterations) {
    result.iterations = iterations;
    result.tree_size = static_cast<std::int64_t>(tree.alive_count());
    result.time_s = clock.seconds();
    if (term.return_tree) result.tree = export_tree(tree);
    return result;
  }
};

}  // namespace mpnet_detail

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
  SteerScratch<S> scratch;
  SteerEdge<S> e;
  std::vector<State> batch_x(s.generator_samples), batch_out(s.generator_samples);
  std::vector<double> scores(s.generator_samples);
  BatchSteer<S> steer(*pool);  // goal connection and polishing
  int current = 0, advances = 0;
  bool stop = false;
  std::int64_t it = 0;
  auto jump = [&] {
    current = search.tree.best_near(S::sample_state(search.rng));
    advances = 0;
  };
  for (; !stop && !search.out_of_budget(it); ++it) {
    search.connect_to_goal(steer, it, stop);
    if (stop) break;
    const Stage stage = stage_of(it, s);
    if (stage == Stage::Explore) {
      search.explore_schedule(it);
      search.explore_batch(std::max(1, s.explore_batch), it, stop, *pool);
      continue;
    }
    State target;
    if (search.rng.uniform01() < s.goal_bias) {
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
  search.finish_first_solution(sampler, steer, it);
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
  std::vector<int> parents(np);
  std::vector<State> from(np), targets(np);
  std::vector<SteerEdge<S>> edges;
  bool stop = false;
  std::int64_t it = 0;
  for (; !stop && !search.out_of_budget(it); ++it) {
    search.connect_to_goal(steer, it, stop);
    if (stop) break;
    const Stage stage = stage_of(it, s);
    if (stage == Stage::Explore) {
      search.explore_schedule(it);
      search.explore_batch(np, it, stop, *pool);
      continue;
    }
    const int greedy = std::min(np, s.greedy_parents);
    const int nearest_goal =
        greedy > 0 || s.goal_bias_nearest ? search.tree.nearest_active(goal) : -1;
    for (int i = 0; i < np; ++i) {
      parents[i] = i < greedy ? nearest_goal : search.tree.best_near(S::sample_state(search.rng));
      from[i] = search.tree.node(parents[i]).x;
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
  search.finish_first_solution(sampler, steer, it);
  return search.finish(it);
}

}  // namespace mpcmpnet
