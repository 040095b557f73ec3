// mpcmpnet report RESULTS_DIR [--out FILE.md]: bench results → markdown tables in the paper's
// layout, SVG box plots and example plans (docs/BENCHMARKS.md, "Reports").
#include <cstdio>
#include <filesystem>

#include "commands.hpp"
#include "mpcmpnet/bench/heldout_report.hpp"
#include "mpcmpnet/bench/results_report.hpp"
#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/core/io.hpp"

namespace mpcmpnet::cli {

namespace {

namespace fs = std::filesystem;

void register_report(CLI::App& app) {
  auto* c = app.add_subcommand(
      "report",
      "Markdown report from bench results: Tables I and II, path costs, box plots, example plans");
  static std::string dir, out, images, title, notes, heldout_dir;
  static bool no_plots = false, no_plans = false;
  c->add_option("RESULTS_DIR", dir,
                "folder holding bench results folders (at any depth) and optionally suite.json")
      ->required();
  c->add_option("--out", out, "markdown file to write (default: RESULTS_DIR/RESULTS.md)");
  c->add_option("--images", images, "folder for the SVG images (default: results/ next to --out)");
  c->add_option("--title", title, "report title");
  c->add_option("--notes", notes,
                "markdown file inserted after the setup (hand-written discussion)");
  c->add_option("--heldout", heldout_dir,
                "a `bench --suite heldout` results folder: its Held-out section goes first, the "
                "report of RESULTS_DIR below it");
  c->add_flag("--no-plots", no_plots, "no box plots");
  c->add_flag("--no-plans", no_plans, "no example plans");
  c->callback([] {
    const bench::ReportInput input = bench::load_results(dir);
    if (out.empty()) out = (fs::path(dir) / "RESULTS.md").string();
    if (images.empty()) images = (fs::path(out).parent_path() / "results").string();
    bench::ReportOptions options;
    if (!title.empty()) options.title = title;
    options.images_link = bench::relative_link(out, images);
    options.plots = !no_plots;
    options.example_plans = !no_plans;
    if (!notes.empty()) options.notes_markdown = read_text_file(notes);
    // A held-out suite (bench --suite heldout) has its own layout: every planner under one
    // stopping rule, the ablations and the time-to-cost plots.
    const bool heldout =
        input.suite.is_object() && input.suite.value("suite", std::string()) == "heldout";
    if (heldout && title.empty()) options.title = "Held-out benchmark";
    bench::Report report =
        heldout ? bench::build_heldout_report(input, options) : bench::build_report(input, options);
    if (!heldout_dir.empty()) {
      bench::ReportOptions first = options;
      first.title.clear();
      first.notes_markdown.clear();
      const bench::Report h = bench::build_heldout_report(bench::load_results(heldout_dir), first);
      // Under the report's title line, before the rest of it.
      const std::size_t end = report.markdown.find("\n\n");
      const std::size_t at = end == std::string::npos ? 0 : end + 2;
      report.markdown.insert(at, h.markdown + "## The paper suite\n\n");
      report.images.insert(report.images.end(), h.images.begin(), h.images.end());
      report.warnings.insert(report.warnings.end(), h.warnings.begin(), h.warnings.end());
    }
    for (const auto& w : report.warnings)
      std::fprintf(stderr, "mpcmpnet report: warning: %s\n", w.c_str());
    bench::write_report(report, out, images);
    std::size_t rows = 0;
    for (const auto& f : input.folders) rows += f.rows.size();
    std::printf("wrote %s (%zu runs from %zu folders)", out.c_str(), rows, input.folders.size());
    if (!report.images.empty())
      std::printf(" and %zu images in %s", report.images.size(), images.c_str());
    std::printf("\n");
  });
}

const Registrar registrar(95, register_report);

}  // namespace

}  // namespace mpcmpnet::cli
