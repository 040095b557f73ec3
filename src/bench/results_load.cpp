// `mpcmpnet report`'s input: every bench results folder under a directory
// (include/mpcmpnet/bench/results_report.hpp).
#include <filesystem>
#include <string>
#include <vector>

#include "mpcmpnet/bench/results_report.hpp"
#include "mpcmpnet/core/error.hpp"

namespace mpcmpnet::bench {

namespace fs = std::filesystem;

// ---- loading -----------------------------------------------------------------------------------
namespace {

// Unlike read_rows, never writes: a torn last line is skipped, not truncated away, because a
// report may run while a bench is still appending to the file.
std::vector<BenchRow> read_rows_readonly(const std::string& path, bool& dropped_torn_line) {
  ParsedRows parsed = parse_rows(read_text_file(path), path);
  if (parsed.torn_last_line) dropped_torn_line = true;
  return std::move(parsed.rows);
}

}  // namespace

ReportInput load_results(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) fail(dir, "no such folder");
  ReportInput in;
  in.dir = dir;
  const fs::path suite = fs::path(dir) / "suite.json";
  if (fs::is_regular_file(suite, ec)) in.suite = read_json_file(suite.string());

  std::vector<fs::path> found;
  auto it =
      fs::recursive_directory_iterator(dir, fs::directory_options::skip_permission_denied, ec);
  if (ec) fail(dir, "cannot list: " + ec.message());
  for (; it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (ec) fail(dir, "cannot list: " + ec.message());
    if (it->path().filename() == "rows.jsonl" && it->is_regular_file(ec))
      found.push_back(it->path());
  }
  if (found.empty()) fail("", "no rows.jsonl under " + dir);

  std::size_t total = 0;
  for (const auto& rows_path : found) {
    ResultsFolder f;
    const fs::path folder = rows_path.parent_path();
    f.path = folder.string();
    f.name = folder.lexically_relative(fs::path(dir)).generic_string();
    if (f.name.empty()) f.name = ".";
    f.rows = read_rows_readonly(rows_path.string(), f.dropped_torn_line);
    const fs::path config = folder / "config.json";
    if (fs::is_regular_file(config, ec)) f.config = read_json_file(config.string());
    const fs::path plans = folder / "plans";
    if (fs::is_directory(plans, ec))
      for (const auto& e : fs::directory_iterator(plans, ec))
        if (e.path().extension() == ".json" && e.is_regular_file(ec))
          f.plan_files.push_back(e.path().string());
    std::sort(f.plan_files.begin(), f.plan_files.end());
    total += f.rows.size();
    in.folders.push_back(std::move(f));
  }
  std::sort(in.folders.begin(), in.folders.end(),
            [](const ResultsFolder& a, const ResultsFolder& b) { return a.name < b.name; });
  if (total == 0)
    fail("", "no rows in the " + std::to_string(found.size()) + " rows.jsonl file(s) under " + dir);
  return in;
}

}  // namespace mpcmpnet::bench
