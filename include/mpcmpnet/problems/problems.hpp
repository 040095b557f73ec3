#pragma once
// Start/goal pairs (docs/SYSTEMS.md, Planning problems), numbered per world, valid and
// de-duplicated. Generation is prefix-stable: the first N problems do not depend on how many
// are asked for.
#include <cstdint>
#include <string>
#include <vector>

#include "mpcmpnet/core/io.hpp"
#include "mpcmpnet/world/world.hpp"

namespace mpcmpnet {

struct Problem {
  int id = 0;
  std::vector<double> start, goal;
};

inline constexpr std::uint64_t kDefaultProblemSeed = 1;

std::vector<Problem> generate_problems(const World& w, int count, std::uint64_t seed);

Json problem_to_json(const Problem& p, const World& w);
std::vector<Problem> load_problems(const std::string& path, const std::string& system);
// The same from the file's text; `path` names it in errors.
std::vector<Problem> problems_from_jsonl(const std::string& text, const std::string& path,
                                         const std::string& system);
void save_problems(const std::string& path, const std::vector<Problem>& problems, const World& w);

}  // namespace mpcmpnet
