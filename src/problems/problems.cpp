#include "mpcmpnet/problems/problems.hpp"

#include <cmath>
#include <set>

#include "mpcmpnet/core/checked.hpp"
#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/core/rng.hpp"
#include "mpcmpnet/systems/registry.hpp"

namespace mpcmpnet {

namespace {

template <System S>
std::vector<Problem> generate_for(const World& w, int count, std::uint64_t seed) {
  Rng r(derive_seed(seed, {static_cast<std::uint64_t>(w.id < 0 ? 0 : w.id)}));
  std::vector<Problem> out;
  std::vector<std::pair<typename S::State, typename S::State>> seen;
  const long max_draws = 2000000L + 20000L * count;
  long draws = 0;
  while (static_cast<int>(out.size()) < count) {
    if (++draws > max_draws)
      fail(w.source_path.empty() ? "problems generate" : w.source_path,
           "could not find " + std::to_string(count) + " valid start/goal pairs (found " +
               std::to_string(out.size()) + "): is the world too cluttered?");
    typename S::State s, g;
    if (!S::sample_problem(r, s, g)) continue;  // the system's rule (its own file)
    if (!is_valid<S>(s, w) || !is_valid<S>(g, w)) continue;
    bool duplicate = false;
    for (const auto& [ps, pg] : seen)
      if (max_component_difference<S>(ps, s) < 1e-9 && max_component_difference<S>(pg, g) < 1e-9)
        duplicate = true;
    if (duplicate) continue;
    seen.emplace_back(s, g);
    Problem p;
    p.id = static_cast<int>(out.size());
    p.start.assign(s.begin(), s.end());
    p.goal.assign(g.begin(), g.end());
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace

std::vector<Problem> generate_problems(const World& w, int count, std::uint64_t seed) {
  if (count < 0) fail("problems generate", "--count must be non-negative");
  return visit_system(w.system, [&](auto s) { return generate_for<decltype(s)>(w, count, seed); });
}

Json problem_to_json(const Problem& p, const World& w) {
  Json j;
  j["id"] = p.id;
  j["system"] = w.system;
  if (w.id >= 0) j["world"] = w.id;
  j["start"] = p.start;
  j["goal"] = p.goal;
  return j;
}

std::vector<Problem> load_problems(const std::string& path, const std::string& system) {
  return problems_from_jsonl(read_text_file(path), path, system);
}

std::vector<Problem> problems_from_jsonl(const std::string& text, const std::string& path,
                                         const std::string& system) {
  const std::size_t n =
      static_cast<std::size_t>(visit_system(system, [](auto s) { return decltype(s)::kStateDim; }));
  std::vector<Problem> out;
  std::set<int> ids;
  int line = 0;
  for (const Json& j : parse_jsonl(text, path)) {
    ++line;
    const std::string where = path + ":" + std::to_string(line);
    Problem p;
    p.id = json_field<int>(require_key(j, "id", where), where + ": \"id\"", 0, 2147483647);
    if (!ids.insert(p.id).second)
      fail(where, "problem id " + std::to_string(p.id) + " appears twice in the file");
    if (auto it = j.find("system");
        it != j.end() && it->is_string() && it->get<std::string>() != system)
      fail(where,
           "problem is for system '" + it->get<std::string>() + "', world is '" + system + "'");
    p.start = require_number_array(require_key(j, "start", where), "start", where, n);
    p.goal = require_number_array(require_key(j, "goal", where), "goal", where, n);
    out.push_back(std::move(p));
  }
  return out;
}

void save_problems(const std::string& path, const std::vector<Problem>& problems, const World& w) {
  std::vector<Json> lines;
  for (const Problem& p : problems) lines.push_back(problem_to_json(p, w));
  write_file_atomic(path, dump_jsonl(lines));
}

}  // namespace mpcmpnet
