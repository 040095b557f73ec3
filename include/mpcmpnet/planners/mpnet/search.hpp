#pragma once
// What both MPC-MPNet planners share (planners/mpnet.hpp): the learned sampler's interface, and
// the search's bookkeeping: one SST tree, the best solution, termination, and the first-solution
// improvement's bound. The stages and post-steps that grow the tree are in explore.hpp (stage 3)
// and goal_steps.hpp (goal connection, polishing).
#include <cmath>
#include <limits>
#include <memory>
#include <span>
#include <stdexcept>
#include <vector>

#include "mpcmpnet/core/thread_pool.hpp"
#include "mpcmpnet/core/timer.hpp"
#include "mpcmpnet/planners/mpnet/settings.hpp"
#include "mpcmpnet/planners/planner.hpp"
#include "mpcmpnet/planners/sst.hpp"
#include "mpcmpnet/planners/tree.hpp"
#include "mpcmpnet/steer/edge.hpp"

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
  // The controller C (optional): u[i], steps[i] = a control within the bounds and how many
  // integration steps to hold it (≥ 1), drawn for x[i] towards the goal; deterministic in
  // `seed`. The learned stage rolls these out instead of steering at G's targets
  // (MpnetSettings::controller_share).
  virtual bool has_controller() const { return false; }
  virtual void sample_controls(std::span<const State> x, const State& goal,
                               std::span<typename S::Control> u, std::span<int> steps,
                               std::uint64_t seed) {
    (void)x, (void)goal, (void)u, (void)steps, (void)seed;
    throw std::logic_error("sample_controls: this sampler has no controller");
  }
  // The same with a goal per state (MpnetSettings::controller_to_generator: G's targets).
  virtual void sample_controls_towards(std::span<const State> x, std::span<const State> goals,
                                       std::span<typename S::Control> u, std::span<int> steps,
                                       std::uint64_t seed) {
    (void)x, (void)goals, (void)u, (void)steps, (void)seed;
    throw std::logic_error("sample_controls_towards: this sampler has no controller");
  }
};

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

// The caller's pool, else a new one of `threads` threads (0 = all cores) owned by `own`.
inline ThreadPool& pool_or_new(ThreadPool* pool, int threads, std::unique_ptr<ThreadPool>& own) {
  if (pool) return *pool;
  own = std::make_unique<ThreadPool>(threads);
  return *own;
}

// The improvement (ImproveSettings): its bound and, once started, its deadline.
struct Improvement {
  double bound = 0;         // ratio × D(start, goal); 0 = no improvement
  std::int64_t until = -1;  // the improvement's last iteration + 1, once started

  // Whether first-solution mode stops at a solution of `cost` (anytime mode never sets the
  // bound). The first solution above the bound starts the improvement instead; while it runs,
  // a solution within the bound stops the search, and over() its deadline.
  bool stops_at(double cost, std::int64_t it, const ImproveSettings& s) {
    if (bound <= 0 || cost <= bound) return true;
    if (until < 0) until = it + 1 + s.iterations;
    return false;
  }
  bool over(std::int64_t it) const { return until >= 0 && it >= until; }
  bool started() const { return until >= 0; }
};

// The search's bookkeeping: tree, best solution, termination.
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
  std::vector<EdgeSegment<S>> edge;  // the segments of the edge being accepted
  Improvement improve;
  // Goal connection (GoalConnectSettings): nodes added near the goal, not yet goal-steered.
  std::vector<int> connect_queue;
  SteerEdge<S> cut_;  // offer_through_goal's

  Search(const World& w, const State& start, const State& g, const Termination& t,
         const MpnetSettings& s, std::uint64_t seed)
      : world(w),
        goal(g),
        term(t),
        settings(s),
        rng(seed),
        tree(s.delta_near, s.delta_drain, S::kDt) {
    tree.reset(start);
    if (s.goal_connect.radius > 0 && S::distance(start, g) < s.goal_connect.radius)
      connect_queue.push_back(0);  // the root, as if just added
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
           improve.over(it) || (term.stop_requested && term.stop_requested());
  }

  // D ranks and estimates (the settings may leave it out: the "w/o D" ablation).
  bool scores_with_d(const LearnedSampler<S>& sampler) const {
    return settings.use_discriminator && sampler.has_discriminator();
  }

  // The improvement's bound, from the discriminator's estimate of the optimal cost (one call).
  void estimate_optimal_cost(LearnedSampler<S>& sampler) {
    const ImproveSettings& s = settings.improve;
    if (s.ratio <= 0 || s.iterations <= 0 || !term.stop_at_first_solution ||
        !scores_with_d(sampler))
      return;
    const State start = tree.node(0).x;
    double h = 0;
    sampler.score(std::span<const State>(&start, 1), goal, std::span<double>(&h, 1));
    if (std::isfinite(h) && h > 0) improve.bound = s.ratio * h;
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
    if (record_solution(result, term, cost, clock.seconds(), it) &&
        improve.stops_at(cost, it, settings.improve))
      stop = true;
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

  // Adds x (reached from `parent` by `edge`) if SST's witness rule keeps it; a node in the goal
  // region is a solution, one near it is queued for goal connection. `witness`: the witness
  // search already run for x (stage 3's batches), else null.
  int accept(int parent, const State& x, double cost, std::int64_t it, bool& stop,
             const typename SstTree<S>::WitnessQuery* witness = nullptr) {
    const int id = witness ? tree.add_if_better(parent, x, cost, edge, *witness)
                           : tree.add_if_better(parent, x, cost, edge);
    if (id >= 0 && in_goal_region<S>(x, goal)) {
      record(tree.path_to(id), cost, it, stop);
    } else if (id >= 0 && settings.goal_connect.radius > 0 &&
               S::distance(x, goal) < settings.goal_connect.radius) {
      connect_queue.push_back(id);
    }
    return id;
  }

  // First-solution mode returns one plan: the time to it is now.
  void report_as_first_solution() {
    result.first_solution_time_s = clock.seconds();
    if (result.threshold_time_s >= 0)
      result.threshold_time_s = std::max(result.threshold_time_s, result.first_solution_time_s);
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

}  // namespace mpcmpnet
