#pragma once
// A plain struct each system's file fills in (S::kBenchmark).
namespace mpcmpnet {

// How a system is benchmarked (docs/BENCHMARKS.md, "Standard suites"): the original study's time
// limits (SST's capped: docs/SYSTEMS.md, "Deliberate differences from the original study"), the
// multiple of the expert's cost SST runs to, the system's column in the study's tables (−1: not
// in the study), and how many problems per world the validation and held-out suites run (0: all).
//
// The study's published Table I cells for the system (mean ± std seconds, seen worlds, then
// unseen in parentheses where published; nullptr: not published), reproduced in the report
// next to ours.
struct StudyTimes {
  const char* mpnet_path = nullptr;
  const char* mpnet_tree = nullptr;
  const char* sst = nullptr;  // to ≤ reference_factor × the expert's cost
  const char* mpnet_path_nod = nullptr;
};

struct BenchmarkProtocol {
  double sst_limit_s = 100, path_limit_s = 50, tree_limit_s = 50;
  double reference_factor = 1.2;
  int study_table_column = -1;
  int family_problems_per_world = 0;
  StudyTimes study_times{};
};

}  // namespace mpcmpnet
