// mpcmpnet data generate | merge | pack | stats | budget
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <mutex>
#include <thread>

#include "commands.hpp"
#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/data/expert.hpp"
#include "mpcmpnet/data/pairs.hpp"
#include "mpcmpnet/problems/problems.hpp"
#include "mpcmpnet/systems/registry.hpp"

namespace mpcmpnet::cli {

namespace {

// Cost reached at budget checkpoints, from one anytime SST run per sample problem.
void budget_study(const std::string& worlds_dir, const std::string& system, int samples,
                  std::int64_t max_iterations, std::uint64_t seed, int threads) {
  std::vector<std::int64_t> checkpoints;
  for (std::int64_t c = 10000; c < max_iterations; c *= 2) checkpoints.push_back(c);
  checkpoints.push_back(max_iterations);
  struct Row {
    int world, problem;
    std::vector<double> cost_at;
  };
  if (!is_known_system(system)) visit_system(system, [](auto) { return 0; });  // names the list
  // Everything that can fail on bad input is read here, before any worker starts.
  std::vector<World> worlds;
  for (int world_id = 0; world_id < std::min(samples, 10); ++world_id) {
    worlds.push_back(load_world(world_base(worlds_dir, world_id) + ".json"));
    if (worlds.back().system != system)
      fail(world_base(worlds_dir, world_id) + ".json",
           "is a " + worlds.back().system + " world, not " + system);
  }
  std::vector<Row> rows(samples);
  std::atomic<int> next{0};
  std::mutex m;
  std::exception_ptr error;  // the first worker's exception, rethrown by the caller
  auto work = [&] {
    for (int i = next++; i < samples; i = next++) try {
        const int world_id = i % 10;
        const World& w = worlds[world_id];
        // Ids 900–999: outside both the test (0–…) and the training (1000+) ranges.
        const int pid = 900 + i / 10;
        const Problem p = generate_problems(w, pid + 1, 1)[pid];
        Termination term;
        term.time_limit_s = 1e9;
        term.max_iterations = max_iterations;
        term.stop_at_first_solution = false;
        const PlanResult r = visit_system(system, [&](auto s) {
          using S = decltype(s);
          typename S::State a, b;
          for (int k = 0; k < S::kStateDim; ++k) a[k] = p.start[k], b[k] = p.goal[k];
          return solve_sst<S>(w, a, b, term,
                              derive_seed(seed, {static_cast<std::uint64_t>(world_id),
                                                 static_cast<std::uint64_t>(pid)}));
        });
        Row row{world_id, pid, {}};
        for (std::int64_t c : checkpoints) {
          double best = NAN;
          for (const auto& h : r.cost_history)
            if (h.iteration < c) best = h.cost;
          row.cost_at.push_back(best);
        }
        std::lock_guard<std::mutex> lock(m);
        rows[i] = row;
        std::fprintf(stderr, "  sample %d (world %d, problem %d) done in %.1f s\n", i, world_id,
                     pid, r.time_s);
      } catch (...) {
        std::lock_guard<std::mutex> lock(m);
        if (!error) error = std::current_exception();
        next = samples;  // the others stop after their current sample
      }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < std::max(1, threads); ++t) pool.emplace_back(work);
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  std::printf("budget study: %s, %d problems, SST anytime up to %lld iterations\n", system.c_str(),
              samples, static_cast<long long>(max_iterations));
  std::printf("%12s %8s %10s %12s\n", "iterations", "solved", "mean cost", "vs final");
  for (std::size_t c = 0; c < checkpoints.size(); ++c) {
    int solved = 0;
    double sum = 0, ratio = 0;
    int both = 0;
    for (const Row& r : rows) {
      if (std::isnan(r.cost_at[c])) continue;
      ++solved;
      sum += r.cost_at[c];
      if (!std::isnan(r.cost_at.back())) {
        ratio += r.cost_at[c] / r.cost_at.back();
        ++both;
      }
    }
    std::printf("%12lld %8d %10.3f %12.3f\n", static_cast<long long>(checkpoints[c]), solved,
                solved ? sum / solved : NAN, both ? ratio / both : NAN);
  }
}

void register_data(CLI::App& app) {
  auto* data = app.add_subcommand("data", "Expert demonstrations: generate, merge, pack, stats");
  data->require_subcommand(1);

  auto* gen = data->add_subcommand("generate",
                                   "Run SST as the expert on every problem (resumable, sharded)");
  static GenerateOptions o;
  static std::string shard;
  gen->add_option("--system", o.config.system, "one of: " + system_names_text())->required();
  gen->add_option("--worlds", o.worlds_dir, "folder with world_XX.json")->required();
  gen->add_option("--split", o.split,
                  "seen (worlds 0-9) | unseen (10-11) | heldout (100-119) | validation (200-219) | "
                  "training (1000-1199); heldout and validation: test role only")
      ->capture_default_str();
  gen->add_option("--role", o.role, "train | test (default: train for seen, test for unseen)");
  add_number(gen, "--problems-per-world", o.problems_per_world, "problems per world", 1, 1e4)
      ->required();
  add_number(gen, "--first-problem", o.first_problem,
             "first problem id (default 0 test, 1000 train)", 0, 2e4);
  gen->add_option("--out", o.out_dir, "dataset folder, e.g. data/<system>")->required();
  gen->add_option("--shard", shard, "k/K: this job's share of the problems");
  add_number(gen, "--threads", o.threads, "worker threads (default: all cores)", 1, 1024);
  add_number(gen, "--iterations", o.config.iterations,
             "SST iterations per problem (default per system)", 1, 1e12);
  add_number(gen, "--seed", o.config.seed, "expert seed", 0, 9.2e18)->capture_default_str();
  add_number(gen, "--problem-seed", o.config.problem_seed, "problem generation seed", 0, 9.2e18)
      ->capture_default_str();
  gen->callback([] {
    if (!is_known_system(o.config.system)) visit_system(o.config.system, [](auto) { return 0; });
    parse_shard(shard, o.shard_index, o.shard_count);
    const GenerateSummary s = generate_expert_data(o);
    pack_dataset(o.out_dir);
    std::printf(
        "%d problems in this shard: %d already done, %d run now (%.1f CPU s), %d solved in all\n",
        s.tasks, s.already_done, s.ran, s.cpu_seconds, s.solved);
    std::printf("packed %s/arrays and %s/manifest.json\n", o.out_dir.c_str(), o.out_dir.c_str());
  });

  auto* merge = data->add_subcommand("merge", "Join shard folders into one dataset");
  static std::vector<std::string> inputs;
  static std::string merge_out;
  merge->add_option("--inputs", inputs, "shard folders")->required();
  merge->add_option("--out", merge_out, "merged dataset folder")->required();
  merge->callback([] {
    merge_datasets(inputs, merge_out);
    std::printf("merged %zu folders into %s\n", inputs.size(), merge_out.c_str());
  });

  auto* pack =
      data->add_subcommand("pack", "Rebuild arrays/*.npy and manifest.json from the records");
  static std::string pack_dir;
  pack->add_option("--data", pack_dir, "dataset folder")->required();
  pack->callback([] {
    pack_dataset(pack_dir);
    std::printf("packed %s\n", pack_dir.c_str());
  });

  auto* stats = data->add_subcommand("stats", "Counts, cost distribution and time spent");
  static std::string stats_dir;
  stats->add_option("--data", stats_dir, "dataset folder")->required();
  stats->callback([] { std::printf("%s", dataset_stats(stats_dir).c_str()); });

  auto* pairs = data->add_subcommand(
      "pairs", "Training pairs (docs/NETWORKS.md) from a dataset's training paths, as .npy");
  static std::string pairs_data, pairs_out, pairs_options;
  pairs->add_option("--data", pairs_data, "dataset folder")->required();
  pairs->add_option("--out", pairs_out, "output folder")->required();
  pairs->add_option("--pairs", pairs_options,
                    "pair options as JSON (docs/NETWORKS.md), e.g. '{\"generator_interval\":0.4}'");
  pairs->callback([] {
    Json j = Json::object();
    if (!pairs_options.empty()) {
      try {
        j = Json::parse(pairs_options);
      } catch (const std::exception& e) {
        fail("--pairs", std::string("malformed JSON: ") + e.what());
      }
    }
    const ExpertDataset d = load_expert_dataset(pairs_data);
    const TrainingPairs p = make_training_pairs(d, PairOptions::from_json(j, "--pairs"));
    write_pairs_npy(p, pairs_out);
    std::printf("wrote training pairs of %s to %s\n", pairs_data.c_str(), pairs_out.c_str());
  });

  auto* budget = data->add_subcommand(
      "budget", "Measure expert cost versus SST iteration budget on sample problems");
  static std::string b_worlds, b_system;
  static int b_samples = 20, b_threads = 0;
  static std::int64_t b_iterations = 1000000;
  static std::uint64_t b_seed = 1;
  budget->add_option("--system", b_system, "system")->required();
  budget->add_option("--worlds", b_worlds, "folder with world_XX.json")->required();
  add_number(budget, "--samples", b_samples, "problems (spread over worlds 0-9)", 1, 1000)
      ->capture_default_str();
  add_number(budget, "--iterations", b_iterations, "largest budget", 1, 1e12)
      ->capture_default_str();
  add_number(budget, "--seed", b_seed, "seed", 0, 9.2e18)->capture_default_str();
  add_number(budget, "--threads", b_threads, "threads (default all cores)", 1, 1024);
  budget->callback([] {
    budget_study(b_worlds, b_system, b_samples, b_iterations, b_seed,
                 b_threads > 0 ? b_threads : static_cast<int>(std::thread::hardware_concurrency()));
  });
}

const Registrar registrar(100, register_data);

}  // namespace

}  // namespace mpcmpnet::cli
