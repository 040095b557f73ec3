#pragma once
// `mpcmpnet report`: benchmark results folders → a markdown report in the paper's layout
// (Table I planning times, Table II discriminator ablation, path costs), with SVG box
// plots and example plans (docs/BENCHMARKS.md, "Reports").
//
// Input: a directory holding, at any depth, bench results folders (rows.jsonl + config.json,
// optionally plans/*.json), and optionally suite.json at its top (written by `bench --suite`).
// The report only reads them: a torn last line of rows.jsonl is skipped, never truncated, so a
// report may be made while a bench is still appending.
#include <string>
#include <vector>

#include "mpcmpnet/bench/bench.hpp"
#include "mpcmpnet/core/io.hpp"

namespace mpcmpnet::bench {

// One bench results folder.
struct ResultsFolder {
  std::string path;  // as found (results dir joined with name)
  std::string name;  // relative to the results dir; "." for the dir itself
  Json config;       // config.json; null when the folder has none
  std::vector<BenchRow> rows;
  std::vector<std::string> plan_files;  // plans/*.json, sorted
  bool dropped_torn_line = false;       // rows.jsonl ended in a line without its newline
};

struct ReportInput {
  std::string dir;
  Json suite;                          // suite.json; null when absent
  std::vector<ResultsFolder> folders;  // sorted by name
};

// Finds every rows.jsonl under `dir`. Throws Error: "DIR: no such folder", "no rows.jsonl under
// DIR", "no rows in the rows.jsonl files under DIR", or "FILE:LINE: …" for a malformed line.
ReportInput load_results(const std::string& dir);

struct ReportOptions {
  std::string title = "MPC-MPNet benchmark results";
  // How the markdown links the images (relative to the markdown file, e.g. "results").
  std::string images_link = "results";
  bool plots = true;          // box plots
  bool example_plans = true;  // render one plan per system (loads plan files and their worlds)
  // Hand-written markdown (e.g. why our numbers differ from the paper's), placed after the setup
  // so regenerating the report keeps it.
  std::string notes_markdown;
};

struct ReportImage {
  std::string file_name;  // e.g. "time_<system>.svg"
  std::string svg;
};

struct Report {
  std::string markdown;
  std::vector<ReportImage> images;    // referenced by the markdown as images_link/file_name
  std::vector<std::string> warnings;  // e.g. a plan that could not be rendered
};

Report build_report(const ReportInput& input, const ReportOptions& options);
inline std::string render_report_markdown(const ReportInput& input, const ReportOptions& options) {
  return build_report(input, options).markdown;
}

// Writes the images into images_dir and then the markdown to out_path, each atomically.
void write_report(const Report& report, const std::string& out_path, const std::string& images_dir);
// `target` as a link from the folder holding `from_file` ("results" for docs/results from
// docs/RESULTS.md).
std::string relative_link(const std::string& from_file, const std::string& target);

// ---- box plots -------------------------------------------------------------------------------
// Tukey box: quartiles (linear interpolation between order statistics), whiskers at the most
// extreme values within 1.5 IQR of the box, the rest outliers. Non-finite values are ignored.
struct BoxStats {
  int n = 0;
  double q1 = kMissing, median = kMissing, q3 = kMissing;
  double whisker_low = kMissing, whisker_high = kMissing;
  std::vector<double> outliers;
};
BoxStats box_stats(std::vector<double> values);

struct BoxSeries {
  std::string name;   // legend entry, e.g. "seen worlds"
  std::string color;  // SVG colour
};
struct BoxGroup {
  std::string label;                        // under the boxes, e.g. "MP-Tree"
  std::vector<std::vector<double>> values;  // one list per series (may be empty)
};
struct BoxPlot {
  std::string title, y_label;
  bool log_y = false;  // values ≤ 0 are drawn at the bottom of the axis
  std::string note = "whiskers 1.5 IQR · circles: outliers";  // under the legend
  std::vector<BoxSeries> series;
  std::vector<BoxGroup> groups;
};
// A standalone SVG: one box (class "box") per non-empty (group, series), outliers as circles
// (class "outlier"), y ticks with grid lines, group labels and sample sizes under the boxes,
// and a legend.
std::string box_plot_svg(const BoxPlot& plot);

}  // namespace mpcmpnet::bench
