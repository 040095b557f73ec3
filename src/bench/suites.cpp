// Standard benchmark suites (SPEC §9, §10).
#include "mpcmpnet/bench/suites.hpp"

#include <filesystem>

#include "mpcmpnet/core/error.hpp"

namespace mpcmpnet::bench {

namespace fs = std::filesystem;

std::vector<std::string> suite_names() {
  return {"paper", "quick"};
}

std::vector<std::string> suite_planners(const std::string& suite) {
  (void)suite;
  return {"mpnet-path", "mpnet-path-nod", "mpnet-tree", "sst", "ompl-sst"};
}

namespace {

bool is_sst_like(const std::string& planner) {
  return planner == "sst" || planner == "ompl-sst";
}

// SPEC §10: MP-Path 50 s (car 100 s, quadrotor 500 s), MP-Tree 50 s, SST until the bound
// (we cap it: 100 s, quadrotor 500 s, so that a run on a problem SST cannot improve ends).
double paper_time_limit(const std::string& system, const std::string& planner) {
  if (is_sst_like(planner)) return system == "quadrotor" ? 500 : 100;
  if (planner == "mpnet-tree") return 50;
  if (system == "car") return 100;
  if (system == "quadrotor") return 500;
  return 50;
}

}  // namespace

std::vector<SuitePart> make_suite(const std::string& suite, const std::vector<std::string>& systems,
                                  const SuiteRoots& roots) {
  bool known = false;
  for (const auto& n : suite_names()) known |= n == suite;
  if (!known) fail("--suite", "unknown suite '" + suite + "' (known: paper, quick)");
  std::vector<SuitePart> parts;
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
