#pragma once
// The standard benchmark suites behind `mpcmpnet bench --suite NAME` (docs/BENCHMARKS.md;
// docs/RESULTS.md). A suite is a list of parts, one per (system, planner), because planners are
// measured under different conditions: the MPC-MPNet planners stop at their first solution; SST
// and OMPL's SST run anytime until they reach factor × the expert cost (the paper's SST time)
// and also report their time to first solution. Each part is an ordinary bench results folder
// (OUT/<system>/<planner>), so every part resumes on its own.
#include <string>
#include <vector>

#include "mpcmpnet/bench/bench.hpp"

namespace mpcmpnet::bench {

struct SuitePart {
  std::string system, planner;
  std::string subdir;  // relative to the suite's results folder
  SuiteSpec spec;
  // Concurrent runs: 1 for mpnet-tree, whose batched steering uses every core in one query
  // (the paper's protocol: one query at a time); 0 = the caller's choice (one run per core).
  int jobs = 0;
};

struct SuiteRoots {
  std::string worlds = "data/worlds";  // <worlds>/<system>/world_XX.json
  std::string data = "data";           // <data>/<system>: expert dataset, test records
  // The held-out family: <heldout>/worlds/<system>/world_1XX.json and <heldout>/<system>.
  std::string heldout = "data/heldout";
  // The validation family, laid out as the held-out one (ids 200–219).
  std::string validation = "data/validation";
};

// "paper": every test problem of the 10 seen and 2 unseen worlds; the original study's time limits
// and SST anytime until ≤ reference_factor × the expert cost, capped (each system's kBenchmark).
// "quick": the same shape on the first test problem of seen worlds 0–3 and unseen worlds 10–11,
// with 10 s for the learned planners and a 20 s cap for SST (≤ 15 min on 2 cores).
// "heldout": every problem of the 20 held-out worlds (ids 100–119, data/heldout), seeds 1–2,
// every planner (the learned ones, their -nolearn ablations, SST, OMPL's SST) under one rule:
// anytime until ≤ 1.2 × the expert cost or 10 s. The MPC-MPNet planners run on two threads,
// one query at a time (OUT/<system>/<planner>); MP-Tree and MP-Path also on one thread, two
// queries at a time (OUT/<system>/<planner>@1).
// "validation": the held-out protocol on the validation family (ids 200–219,
// data/validation), for choosing models and settings: the learned planners and their
// ablations, two threads.
std::vector<std::string> suite_names();
std::vector<std::string> suite_planners(const std::string& suite);
// Parts for `systems` (in that order) × the suite's planners. Throws Error for an unknown suite.
std::vector<SuitePart> make_suite(const std::string& suite, const std::vector<std::string>& systems,
                                  const SuiteRoots& roots);

}  // namespace mpcmpnet::bench
