// mpcmpnet problems generate
#include <cstdio>

#include "commands.hpp"
#include "mpcmpnet/problems/problems.hpp"

namespace mpcmpnet::cli {

namespace {

void register_problems(CLI::App& app) {
  auto* problems = app.add_subcommand("problems", "Start/goal problems for a world");
  problems->require_subcommand(1);
  auto* gen = problems->add_subcommand(
      "generate", "Sample valid, distinct start/goal pairs (docs/SYSTEMS.md) as JSON lines");
  static std::string world_path, out;
  static int count = 10;
  static std::uint64_t seed = kDefaultProblemSeed;
  gen->add_option("--world", world_path, "world JSON")->required();
  add_number(gen, "--count", count, "number of problems", 0, 1e4)->required();
  add_number(gen, "--seed", seed, "seed", 0, 9.2e18)->capture_default_str();
  gen->add_option("--out", out, "output .jsonl (default: stdout)");
  gen->callback([] {
    const World w = load_world(world_path);
    const auto ps = generate_problems(w, count, seed);
    if (out.empty()) {
      for (const Problem& p : ps) std::printf("%s\n", problem_to_json(p, w).dump().c_str());
    } else {
      save_problems(out, ps, w);
      std::fprintf(stderr, "wrote %zu problems to %s\n", ps.size(), out.c_str());
    }
  });
}

const Registrar registrar(30, register_problems);

}  // namespace

}  // namespace mpcmpnet::cli
