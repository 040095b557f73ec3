// mpcmpnet steer: one CEM-MPC steering problem (docs/PLANNERS.md) → the executable edge as JSON.
#include <cstdio>
#include <string>

#include "commands.hpp"
#include "mpcmpnet/planners/presets.hpp"
#include "mpcmpnet/steer/cem.hpp"
#include "mpcmpnet/systems/registry.hpp"

namespace mpcmpnet::cli {

namespace {

template <System S>
typename S::State parse_state(const std::string& text, const std::string& flag) {
  const std::vector<double> v = parse_numbers(text, flag);
  if (static_cast<int>(v.size()) != S::kStateDim)
    fail(flag, std::string("expected ") + std::to_string(S::kStateDim) + " numbers for a " +
                   S::kName + " state, got " + std::to_string(v.size()));
  typename S::State x;
  for (int i = 0; i < S::kStateDim; ++i) x[i] = v[i];
  return x;
}

template <System S>
void steer_one(const World& w, const std::string& start_text, const std::string& target_text,
               SteerMode mode, std::uint64_t seed, const std::string& out_path) {
  const auto start = parse_state<S>(start_text, "--start");
  const auto target = parse_state<S>(target_text, "--target");
  if (!S::in_bounds(start))
    fail("--start",
         "state " + format_vector(start.data(), S::kStateDim) + " is outside the state bounds");
  if (S::collides(start, w))
    fail("--start",
         "state " + format_vector(start.data(), S::kStateDim) + " is in collision with the world");
  if (!S::in_bounds(target))
    fail("--target",
         "state " + format_vector(target.data(), S::kStateDim) + " is outside the state bounds");
  const CemSettings c = cem_defaults<S>(mode);
  validate_cem_settings(c, S::kStateDim, S::kControlDim, "steer");
  Rng rng(seed);
  const SteerEdge<S> e = cem_steer<S>(w, start, target, c, rng);
  nlohmann::ordered_json j = steer_edge_to_json<S>(e);
  j["mode"] = steer_mode_name(mode);
  j["seed"] = seed;
  const std::string text = j.dump(2) + "\n";
  if (!out_path.empty()) write_file_atomic(out_path, text);
  std::fwrite(text.data(), 1, text.size(), stdout);
}

void register_steer(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "steer", "CEM-MPC steering from a start toward a target state; prints the edge as JSON");
  static std::string world_path, start_text, target_text, mode_text = "path", out_path;
  static std::uint64_t seed = 0;
  cmd->add_option("--world", world_path, "world JSON (names the system)")->required();
  cmd->add_option("--start", start_text, "start state, \"a,b,c,...\"")->required();
  cmd->add_option("--target", target_text, "target state, \"a,b,c,...\"")->required();
  cmd->add_option("--mode", mode_text, "CEM parameter set: path or tree")->capture_default_str();
  add_number(cmd, "--seed", seed, "random seed", 0, 9.2e18)->capture_default_str();
  cmd->add_option("--out", out_path, "also write the edge JSON here");
  cmd->callback([] {
    const SteerMode mode = parse_steer_mode(mode_text, "--mode");
    const World w = load_world(world_path);
    visit_system(w.system, [&](auto s) {
      steer_one<decltype(s)>(w, start_text, target_text, mode, seed, out_path);
    });
  });
}

const Registrar registrar(80, register_steer);

}  // namespace

}  // namespace mpcmpnet::cli
