// mpcmpnet verify: exit 0 valid, 1 invalid (one line saying why), 2 bad input.
#include <cstdio>

#include "commands.hpp"
#include "mpcmpnet/plan/verify.hpp"

namespace mpcmpnet::cli {

namespace {

void register_verify(CLI::App& app) {
  auto* v = app.add_subcommand(
      "verify", "Replay a plan's controls and check validity, recorded states and the goal");
  static std::string plan_path;
  v->add_option("--plan", plan_path, "plan JSON")->required();
  v->callback([] {
    const Plan p = load_plan(plan_path);
    const VerifyResult r = verify_plan(p);
    if (r.valid) {
      std::printf("valid: %s\n", r.message.c_str());
    } else {
      std::printf("invalid: %s: %s\n", plan_path.c_str(), r.message.c_str());
      exit_code = 1;
    }
  });
}

const Registrar registrar(60, register_verify);

}  // namespace

}  // namespace mpcmpnet::cli
