// mpcmpnet simulate: batch replay of constant controls (docs/SYSTEMS.md), one output line per case.
#include <cstdio>
#include <string>

#include "commands.hpp"
#include "mpcmpnet/propagate/propagate.hpp"
#include "mpcmpnet/systems/registry.hpp"

namespace mpcmpnet::cli {

namespace {

template <System S>
void simulate_cases(const World& w, const std::vector<Json>& cases, const std::string& path) {
  std::string out;
  for (std::size_t n = 0; n < cases.size(); ++n) {
    const std::string where = path + ":" + std::to_string(n + 1);
    const Json& c = cases[n];
    auto x = array_from_json<S::kStateDim>(require_key(c, "start", where), "start", where);
    auto u = array_from_json<S::kControlDim>(require_key(c, "control", where), "control", where);
    const int steps =
        json_field<int>(require_key(c, "steps", where), where + ": \"steps\"", 0, 1e8);
    // Another step than the system's is allowed here (to study integration error), within reason.
    double dt = S::kDt;
    if (auto it = c.find("dt"); it != c.end())
      dt = json_field<double>(*it, where + ": \"dt\"", 1e-9, 1.0);
    nlohmann::ordered_json r;  // keys in the documented order
    const bool start_valid = is_valid<S>(x, w);
    r["start_valid"] = start_valid;
    int k = 0;
    if (start_valid) k = propagate<S>(x, u, steps, w, dt);
    r["valid_steps"] = k;
    r["state"] = x;
    out += r.dump();
    out += '\n';
  }
  std::fwrite(out.data(), 1, out.size(), stdout);
}

}  // namespace

namespace {

void register_simulate(CLI::App& app) {
  auto* sim = app.add_subcommand(
      "simulate", "Replay constant controls from start states (JSON lines in, JSON lines out)");
  static std::string world_path, cases_path;
  sim->add_option("--world", world_path, "world JSON")->required();
  sim->add_option("--cases", cases_path,
                  "cases .jsonl: {\"start\":[..],\"control\":[..],\"steps\":N[,\"dt\":h]}")
      ->required();
  sim->callback([] {
    const World w = load_world(world_path);
    const auto cases = read_jsonl_file(cases_path);
    visit_system(w.system, [&](auto s) { simulate_cases<decltype(s)>(w, cases, cases_path); });
  });
}

const Registrar registrar(40, register_simulate);

}  // namespace

}  // namespace mpcmpnet::cli
