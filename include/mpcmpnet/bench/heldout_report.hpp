#pragma once
// The "Held-out" section of `mpcmpnet report` for a `bench --suite heldout` results folder
// (docs/BENCHMARKS.md, "The held-out suite"): every planner under one stopping rule (anytime
// until ≤ factor × the expert's cost, or the time limit), side by side per system —
//   * the paper-layout table: solved, time to the first solution and its cost, time to the
//     cost bound (runs that never reach it count at the time limit, so the mean is a lower
//     bound where some did not), and each planner's ratio to SST;
//   * the ablation table: each learned planner against its -nolearn ablation (what G and D
//     contribute), MP-Path against MP-Path w/o D (what D contributes), and the two-thread
//     against the one-thread runs;
//   * a time-to-cost plot per system: median and quartiles over runs of best cost / reference
//     against time (log axis), one line per planner.
#include <string>
#include <vector>

#include "mpcmpnet/bench/results_report.hpp"

namespace mpcmpnet::bench {

// One (system, planner variant) of the suite; `variant` is the folder's last component
// ("mpnet-tree", "mpnet-tree@1" for the one-thread runs).
struct HeldoutLine {
  std::string system, variant;
  int runs = 0, solved = 0, reached = 0;
  double limit_s = kMissing;       // the part's time limit
  double mean_first = kMissing;    // s, over solved runs
  double first_cost = kMissing;    // first solution's cost / reference, mean over solved runs
  double mean_to_cost = kMissing;  // s, over all runs, unreached counted at limit_s
  double median_to_cost = kMissing;
  double final_cost = kMissing;  // best cost / reference, mean over solved runs
  // Solved runs whose planner recorded stages, and those of them whose first solution has at
  // least half of its duration from the learned stages (1–2; docs/PLANNERS.md).
  int staged = 0, learned_half = 0;
};

std::vector<HeldoutLine> heldout_lines(const ReportInput& input);

// Best cost / reference at each of `times` for one run (infinity before its first solution).
std::vector<double> best_cost_ratio_at(const BenchRow& row, const std::vector<double>& times);

// The section's markdown and its plots (time_to_cost_<system>.svg); under "# title" unless
// options.title is empty (the section is then put at the top of another report).
Report build_heldout_report(const ReportInput& input, const ReportOptions& options);

}  // namespace mpcmpnet::bench
