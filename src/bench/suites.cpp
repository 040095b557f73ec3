// Standard benchmark suites (docs/BENCHMARKS.md, "Standard suites").
#include "mpcmpnet/bench/suites.hpp"

#include <filesystem>

#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/systems/registry.hpp"
#include "mpcmpnet/world/generate.hpp"

namespace mpcmpnet::bench {

namespace fs = std::filesystem;

std::vector<std::string> suite_names() {
  return {"paper", "quick", "heldout", "validation"};
}

std::vector<std::string> suite_planners(const std::string& suite) {
  if (suite == "heldout")
    return {"mpnet-tree",         "mpnet-path", "mpnet-path-nod", "mpnet-tree-nolearn",
            "mpnet-path-nolearn", "sst",        "ompl-sst"};
  // Model selection compares the learned planners with their ablations; the search baselines
  // are measured once, on the held-out family.
  if (suite == "validation")
    return {"mpnet-tree", "mpnet-path", "mpnet-path-nod", "mpnet-tree-nolearn",
            "mpnet-path-nolearn"};
  return {"mpnet-path", "mpnet-path-nod", "mpnet-tree", "sst", "ompl-sst"};
}

namespace {

bool is_sst_like(const std::string& planner) {
  return planner == "sst" || planner == "ompl-sst";
}

// The original study's limits (the system's BenchmarkProtocol): MP-Path and MP-Tree as the
// study ran them; SST until the bound, capped so that a run on a problem SST cannot improve ends.
double paper_time_limit(const std::string& system, const std::string& planner) {
  const BenchmarkProtocol p = benchmark_protocol(system);
  if (is_sst_like(planner)) return p.sst_limit_s;
  if (planner == "mpnet-tree") return p.tree_limit_s;
  return p.path_limit_s;
}

}  // namespace

std::vector<SuitePart> make_suite(const std::string& suite, const std::vector<std::string>& systems,
                                  const SuiteRoots& roots) {
  bool known = false;
  for (const auto& n : suite_names()) known |= n == suite;
  if (!known)
    fail("--suite", "unknown suite '" + suite + "' (known: paper, quick, heldout, validation)");
  std::vector<SuitePart> parts;
  if (suite == "heldout" || suite == "validation") {
    const WorldFamily& family = world_family(suite, "--suite");
    const std::string root = suite == "heldout" ? roots.heldout : roots.validation;
    for (const auto& system : systems)
      for (const auto& planner : suite_planners(suite))
        for (const int threads : {2, 1}) {
          // The held-out threads comparison: MP-Tree and MP-Path also run on one thread each,
          // two runs at a time; SST and OMPL's planners are single-threaded.
          const bool mpnet = planner.starts_with("mpnet");
          if (threads == 1 &&
              (suite != "heldout" || (planner != "mpnet-tree" && planner != "mpnet-path")))
            continue;
          SuitePart part;
          part.system = system;
          part.planner = planner;
          part.subdir = (fs::path(system) / (threads == 1 ? planner + "@1" : planner)).string();
          SuiteSpec& s = part.spec;
          s.worlds_dirs = {(fs::path(root) / "worlds" / system).string()};
          s.datasets = {(fs::path(root) / system).string()};
          s.role = "test";
          s.world_ids.clear();
          for (int id = family.first_id; id < family.first_id + family.count; ++id)
            s.world_ids.push_back(id);
          s.problems_per_world = benchmark_protocol(system).family_problems_per_world;
          s.planners = {planner};
          s.seeds = {1, 2};
          // One stopping rule for every planner: anytime until the cost is within 1.2 × the
          // expert's, or 10 s; the time to the first solution is recorded on the way.
          s.anytime = true;
          s.stop_at_reference = true;
          s.reference_factor = 1.2;
          s.time_limit_s = 10;
          if (mpnet && threads == 1) s.params[planner] = Json{{"threads", 1}};
          part.jobs = mpnet && threads == 2 ? 1 : 2;
          parts.push_back(std::move(part));
        }
    return parts;
  }
  for (const auto& system : systems)
    for (const auto& planner : suite_planners(suite)) {
      SuitePart part;
      part.system = system;
      part.planner = planner;
      part.subdir = (fs::path(system) / planner).string();
      SuiteSpec& s = part.spec;
      s.worlds_dirs = {(fs::path(roots.worlds) / system).string()};
      s.datasets = {(fs::path(roots.data) / system).string()};
      s.role = "test";
      s.planners = {planner};
      s.seeds = {1};
      s.anytime = is_sst_like(planner);
      s.stop_at_reference = s.anytime;
      // The learned planners steer on all cores (Tree: the pairs of a batch; Path: the rollouts
      // of its steer), so their parts run one query at a time.
      part.jobs = planner.starts_with("mpnet") ? 1 : 0;
      if (suite == "paper") {
        s.world_ids = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11};
        s.problems_per_world = 0;  // all test problems
        s.time_limit_s = paper_time_limit(system, planner);
      } else {
        s.world_ids = {0, 1, 2, 3, 10, 11};
        s.problems_per_world = 1;
        s.time_limit_s = s.anytime ? 20 : 10;
      }
      parts.push_back(std::move(part));
    }
  return parts;
}

}  // namespace mpcmpnet::bench
