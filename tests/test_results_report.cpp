// `mpcmpnet report`: tables computed from a hand-written results folder (tests/data/
// results_fixture, numbers worked out by hand below), paper figures, box plots, errors.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "mpcmpnet/bench/heldout_report.hpp"
#include "mpcmpnet/bench/results_report.hpp"
#include "mpcmpnet/core/error.hpp"
#include "temp_dir.hpp"

namespace mpcmpnet::bench {
namespace {

namespace fs = std::filesystem;

// The fixture sits next to this source file (CMake compiles it by absolute path).
std::string fixture_dir() {
  return (fs::path(__FILE__).parent_path() / "data" / "results_fixture").string();
}

struct ReportTempDir : mpcmpnet::test_support::TempDir {
  ReportTempDir() : mpcmpnet::test_support::TempDir("mpcmpnet_report_test") {}
};

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

int count(const std::string& haystack, const std::string& needle) {
  int n = 0;
  for (auto pos = haystack.find(needle); pos != std::string::npos;
       pos = haystack.find(needle, pos + 1))
    ++n;
  return n;
}

const std::string kRow =
    R"({"planner":"sst","system":"acrobot","world":0,"problem":0,"seed":1,"success":true,)"
    R"("time_to_first_solution":0.5,"time_to_reference":null,"final_cost":9.0,"reference_cost":8.0,)"
    R"("iterations":10,"tree_nodes":5,"peak_memory_mb":null,"wall_time":0.5,"error":""})";

class ReportFixture : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    input_ = new ReportInput(load_results(fixture_dir()));
    report_ = new Report(build_report(*input_, ReportOptions{}));
  }
  static void TearDownTestSuite() {
    delete report_;
    delete input_;
  }
  static const std::string& md() { return report_->markdown; }
  static const ReportImage* image(const std::string& name) {
    for (const auto& i : report_->images)
      if (i.file_name == name) return &i;
    return nullptr;
  }
  static ReportInput* input_;
  static Report* report_;
};
ReportInput* ReportFixture::input_ = nullptr;
Report* ReportFixture::report_ = nullptr;

TEST_F(ReportFixture, LoadsEveryFolderAtAnyDepth) {
  ASSERT_EQ(input_->folders.size(), 2u);
  EXPECT_EQ(input_->folders[0].name, "baselines/sst");
  EXPECT_EQ(input_->folders[0].rows.size(), 8u);
  EXPECT_EQ(input_->folders[0].plan_files.size(), 2u);
  EXPECT_EQ(input_->folders[1].name, "learned");
  EXPECT_EQ(input_->folders[1].rows.size(), 20u);
  EXPECT_EQ(input_->suite.at("cores"), 2);
  EXPECT_TRUE(report_->warnings.empty());
}

TEST_F(ReportFixture, SetupShowsSuiteAndConditionsPerFolder) {
  EXPECT_NE(md().find("## Setup"), std::string::npos);
  EXPECT_NE(md().find("- CPU: Fixture CPU @ 2.0GHz"), std::string::npos);
  EXPECT_NE(md().find("- Commit: 0000000 (fixture)"), std::string::npos);
  EXPECT_NE(md().find("hand-written test fixture"), std::string::npos);  // the command
  EXPECT_NE(
      md().find(
          "| `baselines/sst` | 8 | acrobot, quadrotor | sst | anytime | 60.0 | spec | true |"),
      std::string::npos);
  EXPECT_NE(
      md().find("| `learned` | 20 | acrobot, quadrotor | mpnet-path, mpnet-path-nod, mpnet-tree | "
                "first-solution | 10.0 | spec | false |"),
      std::string::npos);
}

// Hand-computed from the fixture. acrobot MP-Tree: seen successes 1, 2, 3 s (one failure),
// unseen 0.5, 1.5 s; quadrotor MP-Tree: seen 2.5, 3.5, unseen 4. The columns are acrobot,
// cart-pole, quadrotor, car; cart-pole and car have no rows.
TEST_F(ReportFixture, TableOneMeansStdsInPaperLayout) {
  EXPECT_NE(md().find("| method | acrobot | cart-pole | quadrotor | car |"), std::string::npos);
  EXPECT_NE(
      md().find("| MP-Tree | 2.00 ± 1.00 (1.00 ± 0.707) | – | 3.00 ± 0.707 (4.00 ± 0.00) | – |"),
      std::string::npos)
      << md();
  // 0.2, 0.4, 0.6, 0.8 s seen; the only unseen run failed; quadrotor 0.05 s and a failure.
  EXPECT_NE(md().find("| MP-Path | 0.500 ± 0.258 (–) | – | 0.0500 ± 0.00 (–) | – |"),
            std::string::npos);
  EXPECT_NE(md().find("| MP-Path w/o D | 2.00 ± 1.41 (–) | – | – | – |"), std::string::npos);
  // SST to reference (1.2×, quadrotor 1.4×): reached in 5, 7 s of 4 seen runs, 10 s of 2 unseen.
  EXPECT_NE(
      md().find(
          "| SST (to ≤1.2× expert) | 6.00 ± 1.41 (10.00 ± 0.00) | – | 20.00 ± 0.00 (–) | – |"),
      std::string::npos);
  EXPECT_NE(
      md().find(
          "| SST (first solution) | 0.250 ± 0.129 (0.600 ± 0.141) | – | 1.50 ± 0.707 (–) | – |"),
      std::string::npos);
  EXPECT_NE(md().find("acrobot 1.2×, quadrotor 1.4×"), std::string::npos);
  // The fixture's SST ran anytime: no first-solution caution.
  EXPECT_EQ(md().find("Caution:"), std::string::npos);
}

TEST_F(ReportFixture, TableOneMediansAndSuccessRates) {
  EXPECT_NE(md().find("| MP-Tree | 2.00 (1.00) | – | 3.00 (4.00) | – |"), std::string::npos);
  EXPECT_NE(md().find("| MP-Tree | 3/4 = 75 % (2/2 = 100 %) | – | 2/2 = 100 % (1/1 = 100 %) | – |"),
            std::string::npos);
  EXPECT_NE(md().find("| MP-Path | 4/4 = 100 % (0/1 = 0 %) | – | 1/2 = 50 % (–) | – |"),
            std::string::npos);
  // Success to reference: runs that reached it / runs with an expert cost.
  EXPECT_NE(
      md().find("| SST (to ≤1.2× expert) | 2/4 = 50 % (1/2 = 50 %) | – | 1/2 = 50 % (–) | – |"),
      std::string::npos);
  EXPECT_NE(
      md().find("| SST (first solution) | 4/4 = 100 % (2/2 = 100 %) | – | 2/2 = 100 % (–) | – |"),
      std::string::npos);
}

// Solved within 10 s: the quadrotor SST reached its reference at 20 s only, so it counts
// there as a success but not within 10 s; every other time in the fixture is at most 10 s.
TEST_F(ReportFixture, TableOneCountsRunsSolvedWithinTenSeconds) {
  const auto at = md().find("Solved within 10 s");
  ASSERT_NE(at, std::string::npos);
  const std::string table = md().substr(at, md().find("Table I as published") - at);
  EXPECT_NE(
      table.find("| SST (to ≤1.2× expert) | 2/4 = 50 % (1/2 = 50 %) | – | 0/2 = 0 % (–) | – |"),
      std::string::npos)
      << table;
  EXPECT_NE(
      table.find("| MP-Tree | 3/4 = 75 % (2/2 = 100 %) | – | 2/2 = 100 % (1/1 = 100 %) | – |"),
      std::string::npos);
}

TEST_F(ReportFixture, PaperFiguresFromSpec) {
  EXPECT_NE(md().find("paper (GTX 1080 + i7×8)"), std::string::npos);
  EXPECT_NE(md().find("| MP-Path — paper | 5.09±6.87 (9.88±8.70) | 4.74±7.37 (7.93±9.13) | "
                      "0.46±2.12 (0.41±1.12) | 8.96±12.33 (19.10±21.25) |"),
            std::string::npos);
  EXPECT_NE(md().find("| MP-Tree — paper | 4.19±6.03 (6.13±7.90) | 4.43±6.07 (4.36±5.55) | "
                      "2.26±3.26 (1.78±2.45) | 7.51±8.72 (8.40±11.48) |"),
            std::string::npos);
  EXPECT_NE(md().find("| 28.32±20.53 (21.37±23.02) | 14.99±14.29 (12.21±10.11) | "
                      "143.69±143.43 (251.03±197.83) | 41.69±70.31 (28.16±40.00) |"),
            std::string::npos);
  EXPECT_NE(
      md().find("| MP-Path w/o D — paper | 8.14±10.37 | 5.43±8.59 | 0.81±4.11 | 13.29±13.36 |"),
      std::string::npos);
  EXPECT_NE(md().find("MP-Tree 90–100 %, MP-Path 85–95 %"), std::string::npos);
}

TEST_F(ReportFixture, TableTwoDiscriminatorAblation) {
  const auto at = md().find("## Table II");
  ASSERT_NE(at, std::string::npos);
  const std::string t2 = md().substr(at);
  // Seen worlds only: MP-Path 0.2…0.8 s, costs 10…13; w/o D 1 and 3 s of 4 runs, costs 12, 16.
  EXPECT_NE(
      t2.find("| acrobot | MP-Path | 0.500 ± 0.258 | 0.500 | 4/4 = 100 % | 11.50 | 5.09±6.87 |"),
      std::string::npos);
  EXPECT_NE(
      t2.find("| acrobot | MP-Path w/o D | 2.00 ± 1.41 | 2.00 | 2/4 = 50 % | 14.00 | 8.14±10.37 |"),
      std::string::npos);
  EXPECT_NE(t2.find("| quadrotor | MP-Path w/o D | – | – | – | – | 0.81±4.11 |"),
            std::string::npos);
  EXPECT_NE(t2.find("| car | MP-Path | – | – | – | – | 8.96±12.33 |"), std::string::npos);
}

TEST_F(ReportFixture, PathCostAndRatioToExpert) {
  const auto at = md().find("## Path cost");
  ASSERT_NE(at, std::string::npos);
  const std::string pc = md().substr(at);
  // acrobot MP-Tree costs 10, 12, 14 (refs 8, 10, 10) and unseen 9 (ref 9), 11 (no ref);
  // quadrotor 20, 22 (refs 18, 20) and unseen 25 (ref 20).
  EXPECT_NE(
      pc.find("| MP-Tree | 12.00 ± 2.00 (10.00 ± 1.41) | – | 21.00 ± 1.41 (25.00 ± 0.00) | – |"),
      std::string::npos);
  EXPECT_NE(pc.find("| MP-Tree | 1.28× (1.00×) | – | 1.11× (1.25×) | – |"), std::string::npos);
}

TEST_F(ReportFixture, BoxPlotsAndExamplePlanEmbedded) {
  for (const char* name : {"time_acrobot.svg", "cost_acrobot.svg", "time_quadrotor.svg",
                           "cost_quadrotor.svg", "plan_acrobot.svg"}) {
    const ReportImage* img = image(name);
    ASSERT_NE(img, nullptr) << name;
    EXPECT_NE(img->svg.find("<svg"), std::string::npos) << name;
    EXPECT_NE(img->svg.find("</svg>"), std::string::npos) << name;
    EXPECT_NE(md().find(std::string("](results/") + name + ")"), std::string::npos) << name;
  }
  EXPECT_EQ(image("time_cartpole.svg"), nullptr);  // no rows, no plot
  // acrobot time: MP-Path (seen), MP-Tree (seen, unseen), MP-Path w/o D (seen), SST to reference
  // (seen, unseen), SST first solution (seen, unseen).
  const std::string& t = image("time_acrobot.svg")->svg;
  EXPECT_EQ(t.rfind("<?xml", 0), 0u);
  EXPECT_NE(t.find("<svg xmlns"), std::string::npos);
  EXPECT_EQ(count(t, "class=\"box\""), 8);
  EXPECT_NE(t.find(">MP-Path w/o D</text>"), std::string::npos);
  EXPECT_NE(t.find(">(to ≤1.2× expert)</text>"), std::string::npos);
  EXPECT_NE(t.find(">10</text>"), std::string::npos);  // log axis, 0.1 … 10 s
  EXPECT_NE(t.find(">0.1</text>"), std::string::npos);
  // The lowest problem id of the two saved plans.
  EXPECT_NE(md().find("SST, world 0 (seen), problem 0, seed 1, cost 16.80 s"), std::string::npos);
}

// RESULTS_DIR/trees/*.json: plans that carry their search tree are drawn with it; a plan
// without one is skipped with a warning.
TEST(ResultsReport, SearchTreesSection) {
  ReportTempDir tmp;
  fs::copy(fixture_dir(), tmp.path, fs::copy_options::recursive);
  const fs::path plan = tmp.path / "baselines" / "sst" / "plans" / "acrobot_sst_w00_p00000_s1.json";
  Json j = Json::parse(read(plan));  // its world is inline
  j["tree"] = {
      {"nodes", {{{"parent", -1}, {"cost", 0}, {"state", j["start"]}, {"edge", Json::array()}}}}};
  write(tmp.path / "trees" / "acrobot_sst.json", j.dump());
  Json plain = Json::parse(read(plan));
  write(tmp.path / "trees" / "b_no_tree.json", plain.dump());
  const ReportInput in = load_results(tmp.path.string());
  const Report r = build_report(in, ReportOptions{});
  ASSERT_NE(r.markdown.find("## Search trees"), std::string::npos);
  EXPECT_NE(r.markdown.find("](results/tree_acrobot_sst.svg)"), std::string::npos);
  bool drawn = false;
  for (const auto& i : r.images)
    if (i.file_name == "tree_acrobot_sst.svg")
      drawn = i.svg.find("tree-nodes") != std::string::npos;
  EXPECT_TRUE(drawn);
  int warned = 0;
  for (const auto& w : r.warnings) warned += w.find("b_no_tree.json") != std::string::npos;
  EXPECT_EQ(warned, 1);
}

TEST_F(ReportFixture, HandWrittenNotesGoAfterTheSetup) {
  ReportOptions o;
  o.example_plans = false;
  o.notes_markdown = "## Why our numbers differ\n\nmeasured reasons";
  const Report r = build_report(*input_, o);
  const auto notes = r.markdown.find("## Why our numbers differ\n\nmeasured reasons\n\n");
  ASSERT_NE(notes, std::string::npos);
  EXPECT_LT(r.markdown.find("## Setup"), notes);
  EXPECT_LT(notes, r.markdown.find("## Table I"));
}

TEST(BoxPlot, StatsUseTukeyFences) {
  const BoxStats b = box_stats({4, 1, 3, 2, 100, NAN});
  EXPECT_EQ(b.n, 5);
  EXPECT_DOUBLE_EQ(b.q1, 2);
  EXPECT_DOUBLE_EQ(b.median, 3);
  EXPECT_DOUBLE_EQ(b.q3, 4);
  EXPECT_DOUBLE_EQ(b.whisker_low, 1);
  EXPECT_DOUBLE_EQ(b.whisker_high, 4);  // 100 > 4 + 1.5 × 2
  ASSERT_EQ(b.outliers.size(), 1u);
  EXPECT_DOUBLE_EQ(b.outliers[0], 100);
  EXPECT_DOUBLE_EQ(box_stats({1, 2, 3, 4}).median, 2.5);
  EXPECT_EQ(box_stats({}).n, 0);
}

TEST(BoxPlot, OneBoxPerPlannerWellFormed) {
  BoxPlot p;
  p.title = "a & b";
  p.y_label = "time (s)";
  p.log_y = true;
  p.series = {{"seen worlds", "#4c72b0"}};
  p.groups = {
      {"MP-Path", {{0.01, 0.02, 0.03}}}, {"MP-Tree", {{1, 2, 3, 50}}}, {"SST", {{30, 60, 120}}}};
  const std::string svg = box_plot_svg(p);
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_NE(svg.find("\n<svg xmlns=\"http://www.w3.org/2000/svg\""), std::string::npos);
  EXPECT_EQ(svg.substr(svg.size() - 7), "</svg>\n");
  EXPECT_EQ(count(svg, "class=\"box\""), 3);
  EXPECT_EQ(count(svg, "class=\"group-label\""), 3);
  EXPECT_EQ(count(svg, "<g"), count(svg, "</g>"));
  EXPECT_NE(svg.find("a &amp; b"), std::string::npos);
  EXPECT_EQ(svg.find("nan"), std::string::npos);
  EXPECT_EQ(svg.find("inf"), std::string::npos);
  for (const char* tick : {">0.01</text>", ">1</text>", ">100</text>"})
    EXPECT_NE(svg.find(tick), std::string::npos) << tick;
  // An empty series draws no box but keeps its place; no data at all still makes an SVG.
  p.groups[1].values[0].clear();
  EXPECT_EQ(count(box_plot_svg(p), "class=\"box\""), 2);
  p.groups.clear();
  EXPECT_NE(box_plot_svg(p).find("no data"), std::string::npos);
}

TEST(ResultsReport, ErrorsOnMissingOrEmptyInput) {
  ReportTempDir tmp;
  try {
    load_results(tmp.path.string());
    FAIL() << "no error for an empty folder";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "no rows.jsonl under " + tmp.path.string());
  }
  try {
    load_results((tmp.path / "nonexistent").string());
    FAIL() << "no error for a missing folder";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("nonexistent: no such folder"), std::string::npos);
  }
  write(tmp.path / "a" / "rows.jsonl", "");
  EXPECT_THROW(load_results(tmp.path.string()), Error);
}

TEST(ResultsReport, MalformedLineNamesTheFile) {
  ReportTempDir tmp;
  const fs::path rows = tmp.path / "x" / "rows.jsonl";
  write(rows, kRow + "\n{\"planner\": \"sst\", oops\n" + kRow + "\n");
  try {
    load_results(tmp.path.string());
    FAIL() << "no error for a malformed line";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(rows.string() + ":2: malformed JSON", 0), 0u) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos);
  }
  // A well-formed object that is not a row (no planner) is an error too.
  write(rows, kRow + "\n{\"system\": \"acrobot\"}\n");
  try {
    load_results(tmp.path.string());
    FAIL() << "no error for a row without a planner";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(rows.string() + ":2"), std::string::npos) << e.what();
  }
}

TEST(ResultsReport, TornLastLineSkippedAndFileLeftAlone) {
  ReportTempDir tmp;
  const fs::path rows = tmp.path / "rows.jsonl";
  const std::string text = kRow + "\n" + kRow.substr(0, 40);
  write(rows, text);
  const ReportInput in = load_results(tmp.path.string());
  ASSERT_EQ(in.folders.size(), 1u);
  EXPECT_EQ(in.folders[0].name, ".");
  EXPECT_EQ(in.folders[0].rows.size(), 1u);
  EXPECT_TRUE(in.folders[0].dropped_torn_line);
  EXPECT_EQ(read(rows), text);  // a bench may still be appending: never truncate
  const Report r = build_report(in, ReportOptions{});
  EXPECT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.markdown.find("incomplete line"), std::string::npos);
  // No config.json: conditions unknown, the report still comes out; no plans, no example.
  EXPECT_NE(r.markdown.find("| `.` | 1 | acrobot | sst | ? | ? | ? | ? | ? |"), std::string::npos);
  EXPECT_NE(r.markdown.find("No suite.json"), std::string::npos);
  EXPECT_NE(r.markdown.find("No results folder has plans/*.json"), std::string::npos);
}

TEST(ResultsReport, UnknownNamesKeptAndOtherReferenceFactorsNamed) {
  ReportTempDir tmp;
  std::string other = kRow;
  other.replace(other.find("\"sst\""), 5, "\"my-planner\"");
  other.replace(other.find("\"acrobot\""), 9, "\"boat\"");
  write(tmp.path / "a" / "rows.jsonl", kRow + "\n" + other + "\n");
  write(
      tmp.path / "a" / "config.json",
      R"({"conditions": {"mode": "first-solution", "reference_factor": 1.5, "time_limit_s": 5.0}})");
  const Report r = build_report(load_results(tmp.path.string()), ReportOptions{});
  EXPECT_NE(r.markdown.find("| method | acrobot | cart-pole | quadrotor | car | boat |"),
            std::string::npos);
  EXPECT_NE(r.markdown.find("| my-planner | – | – | – | – | 0.500 ± 0.00 (–) |"),
            std::string::npos);
  // A factor other than the paper's (1.2, quadrotor 1.4): a neutral label, the factor listed,
  // the first-solution caution.
  EXPECT_NE(r.markdown.find("| SST (to reference) | 0/1 = 0 % (–) | – | – | – | – |"),
            std::string::npos)
      << r.markdown;
  EXPECT_NE(r.markdown.find("acrobot 1.5×"), std::string::npos);
  EXPECT_NE(r.markdown.find("Caution: `a`"), std::string::npos);
}

TEST(ResultsReport, WritesMarkdownAndImagesWithRelativeLinks) {
  ReportTempDir tmp;
  const std::string out = (tmp.path / "docs" / "RESULTS.md").string();
  const std::string images = (tmp.path / "docs" / "results").string();
  EXPECT_EQ(relative_link(out, images), "results");
  EXPECT_EQ(relative_link(out, (tmp.path / "img").string()), "../img");
  ReportOptions o;
  o.images_link = relative_link(out, images);
  o.example_plans = false;
  const Report r = build_report(load_results(fixture_dir()), o);
  write_report(r, out, images);
  EXPECT_EQ(read(out), r.markdown);
  EXPECT_EQ(r.images.size(), 4u);  // two plots per system, no plan
  for (const auto& img : r.images) EXPECT_EQ(read(fs::path(images) / img.file_name), img.svg);
  for (const auto& e : fs::directory_iterator(tmp.path / "docs"))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos);  // temp files renamed
}

}  // namespace

TEST(ResultsReport, SuiteRunInSeveralInvocationsListsItsCommitsOnOneLine) {
  ReportTempDir tmp;
  write(tmp.path / "a" / "rows.jsonl", kRow + "\n");
  write(tmp.path / "suite.json", R"({"suite": "paper", "commit": "aaa111\nbbb222\n"})");
  const Report r = build_report(load_results(tmp.path.string()), ReportOptions{});
  EXPECT_NE(r.markdown.find("- Commit: aaa111, bbb222\n"), std::string::npos) << r.markdown;
}

}  // namespace mpcmpnet::bench

// ---- the held-out suite's section -----------------------------------------------------------

namespace {
mpcmpnet::bench::BenchRow heldout_row(const std::string& planner, double first, double reached,
                                      double ref) {
  mpcmpnet::bench::BenchRow r;
  r.planner = planner;
  r.system = "car";
  r.success = true;
  r.reference_cost = ref;
  r.time_to_first_solution = first;
  r.time_to_reference = reached;
  r.cost_history = {{first, 2 * ref, 1}};
  if (std::isfinite(reached)) r.cost_history.push_back({reached, 1.1 * ref, 2});
  r.final_cost = r.cost_history.back().cost;
  return r;
}
}  // namespace

TEST(HeldoutReport, TablesAblationsAndTimeToCostPlot) {
  using namespace mpcmpnet::bench;
  ReportInput in;
  in.suite = mpcmpnet::Json{{"suite", "heldout"}, {"command", "bench --suite heldout"}};
  auto folder = [&](const std::string& name, std::vector<BenchRow> rows) {
    ResultsFolder f;
    f.name = "car/" + name;
    f.config = mpcmpnet::Json{{"conditions", {{"time_limit_s", 10.0}}}};
    f.rows = std::move(rows);
    in.folders.push_back(f);
  };
  const double nan = kMissing;
  folder("mpnet-tree",
         {heldout_row("mpnet-tree", 0.1, 0.2, 10), heldout_row("mpnet-tree", 0.1, 0.4, 10)});
  folder("mpnet-tree-nolearn", {heldout_row("mpnet-tree-nolearn", 0.5, 2.0, 10),
                                heldout_row("mpnet-tree-nolearn", 1, nan, 10)});
  folder("sst", {heldout_row("sst", 0.2, 3.0, 10), heldout_row("sst", 0.2, 5.0, 10)});
  const auto lines = heldout_lines(in);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0].variant, "mpnet-tree");
  EXPECT_NEAR(lines[0].mean_to_cost, 0.3, 1e-12);
  EXPECT_EQ(lines[1].variant, "mpnet-tree-nolearn");
  EXPECT_EQ(lines[1].reached, 1);
  EXPECT_NEAR(lines[1].mean_to_cost, 6.0, 1e-12);  // the unreached run counts at the 10 s limit
  EXPECT_NEAR(lines[0].first_cost, 2.0, 1e-12);
  EXPECT_NEAR(lines[0].final_cost, 1.1, 1e-12);
  const auto at = best_cost_ratio_at(in.folders[0].rows[0], {0.05, 0.15, 0.5});
  EXPECT_TRUE(std::isinf(at[0]));
  EXPECT_DOUBLE_EQ(at[1], 2.0);
  EXPECT_DOUBLE_EQ(at[2], 1.1);
  ReportOptions opt;
  const Report rep = build_heldout_report(in, opt);
  EXPECT_NE(rep.markdown.find("## Held-out"), std::string::npos);
  EXPECT_NE(rep.markdown.find("| MP-Tree | 2 | 100.0 % |"), std::string::npos) << rep.markdown;
  EXPECT_NE(rep.markdown.find("13.3×"), std::string::npos) << rep.markdown;     // SST 4.0 s / 0.3 s
  EXPECT_NE(rep.markdown.find("they pay"), std::string::npos) << rep.markdown;  // 6.0 / 0.3 = 20×
  ASSERT_EQ(rep.images.size(), 1u);
  EXPECT_EQ(rep.images[0].file_name, "time_to_cost_car.svg");
  EXPECT_EQ(count(rep.images[0].svg, "<polyline class=\"median\""), 3) << rep.images[0].svg;
}
