// Steering benchmarks, for every registered system: raw propagation, the SoA rollout kernel inside
// CEM, single steer latency (Path parameters) and batch throughput (Tree parameters) on 1 and 2
// threads. All on the cluttered world generate_world(system, 0); starts are valid random states,
// targets random states in bounds (the planners' situation: most rollouts end in a collision or run
// their full duration).
//
//   ./build/bench/mpcmpnet_bench_steer --benchmark_min_time=0.5
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "mpcmpnet/core/thread_pool.hpp"
#include "mpcmpnet/planners/presets.hpp"
#include "mpcmpnet/propagate/propagate.hpp"
#include "mpcmpnet/steer/batch.hpp"
#include "mpcmpnet/steer/cem.hpp"
#include "mpcmpnet/systems/registry.hpp"
#include "mpcmpnet/world/generate.hpp"

using namespace mpcmpnet;

namespace {

template <class S>
struct Problems {
  World w;
  std::vector<typename S::State> starts, targets;
  explicit Problems(int n, std::uint64_t seed = 1) : w(generate_world(S::kName, 0)) {
    Rng r(seed);
    while (static_cast<int>(starts.size()) < n) {
      auto x = S::sample_state(r);
      if (!is_valid<S>(x, w)) continue;
      starts.push_back(x);
      targets.push_back(S::sample_state(r));
    }
  }
};

// Raw propagation: scalar propagate<S> with random controls, 50-step chunks from valid starts
// (a chunk that goes invalid restarts from the next start). Counter: steps/s.
template <class S>
void BM_PropagateScalar(benchmark::State& state) {
  Problems<S> p(256);
  Rng r(2);
  std::vector<typename S::Control> us(256);
  for (auto& u : us) u = sample_control<S>(r);
  std::int64_t steps = 0;
  std::size_t k = 0;
  auto x = p.starts[0];
  for (auto _ : state) {
    const int done = propagate<S>(x, us[k % us.size()], 50, p.w);
    steps += done + (done < 50);  // an invalid step is simulated too
    benchmark::DoNotOptimize(x);
    if (done < 50 || (k & 7) == 7) x = p.starts[k % p.starts.size()];
    ++k;
  }
  state.counters["steps/s"] =
      benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
}

// The rollout kernels of CEM alone: 32 samples, Tree parameters' segment count, random
// controls/durations as in shooting. Lockstep = all samples advance one step at a time over the
// SoA state; SampleMajor = what CEM uses (each sample runs to its end; on systems with a lane
// step, four samples per register); SampleMajorScalar = the one-sample-at-a-time kernel, for
// the lane kernel's gain. Counter: steps/s.
enum class Kernel { Lockstep, SampleMajor, SampleMajorScalar };
template <class S, Kernel kKernel>
void BM_Rollout(benchmark::State& state) {
  Problems<S> p(64);
  const CemSettings c = cem_defaults<S>(SteerMode::Tree);
  SteerScratch<S> sc;
  Rng r(3);
  const int n = 32;
  std::int64_t steps = 0;
  std::size_t k = 0;
  for (auto _ : state) {
    state.PauseTiming();
    sc.prepare(n, c.n_t);
    for (int i = 0; i < n; ++i)
      for (int s = 0; s < c.n_t; ++s) {
        for (int q = 0; q < S::kControlDim; ++q)
          sc.U(s, q, i) = r.uniform(S::kControlLo[q], S::kControlHi[q]);
        sc.Steps(s, i) = steer_detail::duration_steps(r.uniform(0.0, c.t_max), S::kDt);
      }
    state.ResumeTiming();
    const std::size_t j = k++ % p.starts.size();
    if constexpr (kKernel == Kernel::Lockstep) {
      steps += steer_detail::rollout_lockstep<S>(p.w, p.starts[j], p.targets[j], c, sc);
    } else if constexpr (kKernel == Kernel::SampleMajor) {
      steps += steer_detail::rollout<S>(p.w, p.starts[j], p.targets[j], c, sc);
    } else {
      bool any_valid = false;
      steps += steer_detail::rollout_range_scalar<S>(p.w, p.starts[j], p.targets[j], c, sc, 0, n,
                                                     any_valid);
    }
  }
  state.counters["steps/s"] =
      benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
}

// One CEM solve with Path parameters, its rollouts over a pool of state.range(0) threads (1:
// no pool, the single-thread kernel). Counters: rollout steps/s achieved inside CEM (all work
// of the solve counted in the time), iterations per solve.
template <class S>
void BM_SteerPath(benchmark::State& state) {
  Problems<S> p(64);
  const CemSettings c = cem_defaults<S>(SteerMode::Path);
  SteerScratch<S> sc;
  SteerEdge<S> e;
  const int threads = static_cast<int>(state.range(0));
  ThreadPool pool(threads);
  ThreadPool* use = threads > 1 ? &pool : nullptr;
  std::int64_t steps = 0, its = 0, solves = 0;
  std::size_t k = 0;
  for (auto _ : state) {
    const std::size_t j = k % p.starts.size();
    Rng rng(steer_pair_seed(7, k++));
    cem_steer<S>(p.w, p.starts[j], p.targets[j], c, rng, sc, e, use);
    steps += e.steps_simulated;
    its += e.iterations;
    ++solves;
    benchmark::DoNotOptimize(e.loss);
  }
  state.counters["steps/s"] =
      benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
  state.counters["it/solve"] = static_cast<double>(its) / static_cast<double>(solves);
}

// A batch of the Tree's NP pairs with its CEM settings over a pool of state.range(0) threads.
// Counters: pairs/s, rollout steps/s.
template <class S>
void BM_BatchTree(benchmark::State& state) {
  const MpnetSettings m = mpnet_defaults<S>(SteerMode::Tree);
  const CemSettings& c = m.cem;
  Problems<S> p(m.batch);
  ThreadPool pool(static_cast<int>(state.range(0)));
  BatchSteer<S> batch(pool);
  std::vector<SteerEdge<S>> out;
  std::int64_t steps = 0, pairs = 0;
  std::uint64_t seed = 0;
  for (auto _ : state) {
    batch.cem(p.w, p.starts, p.targets, c, seed++, out);
    for (const auto& e : out) steps += e.steps_simulated;
    pairs += static_cast<std::int64_t>(out.size());
  }
  state.counters["pairs/s"] =
      benchmark::Counter(static_cast<double>(pairs), benchmark::Counter::kIsRate);
  state.counters["steps/s"] =
      benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
}

// Every benchmark above for one system, named BM_<what><system>.
template <class S>
void register_system() {
  const std::string s = std::string("<") + S::kName + ">";
  benchmark::RegisterBenchmark(("BM_PropagateScalar" + s).c_str(), BM_PropagateScalar<S>);
  benchmark::RegisterBenchmark(("BM_RolloutLockstep" + s).c_str(), BM_Rollout<S, Kernel::Lockstep>);
  benchmark::RegisterBenchmark(("BM_RolloutSampleMajor" + s).c_str(),
                               BM_Rollout<S, Kernel::SampleMajor>);
  benchmark::RegisterBenchmark(("BM_RolloutSampleMajorScalar" + s).c_str(),
                               BM_Rollout<S, Kernel::SampleMajorScalar>);
  benchmark::RegisterBenchmark(("BM_SteerPath" + s).c_str(), BM_SteerPath<S>)
      ->Arg(1)
      ->Arg(2)
      ->Unit(benchmark::kMicrosecond)
      ->UseRealTime();
  benchmark::RegisterBenchmark(("BM_BatchTree" + s).c_str(), BM_BatchTree<S>)
      ->Arg(1)
      ->Arg(2)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
}

template <class... S>
void register_all(SystemList<S...>) {
  (register_system<S>(), ...);
}

}  // namespace

int main(int argc, char** argv) {
  register_all(Systems{});
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
