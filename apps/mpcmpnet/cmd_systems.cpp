// mpcmpnet systems: the registered systems, one per line (name, label, state and control
// dimensions), so that scripts take the list from the binary instead of writing it out.
#include <cstdio>
#include <string>

#include "commands.hpp"
#include "mpcmpnet/systems/registry.hpp"

namespace mpcmpnet::cli {

namespace {

void register_systems(CLI::App& app) {
  auto* c = app.add_subcommand("systems", "List the registered systems");
  static bool names_only = false;
  c->add_flag("--names", names_only, "the names only, one per line");
  c->callback([] {
    for (const char* name : kSystemNames)
      visit_system(name, [](auto s) {
        using S = decltype(s);
        if (names_only)
          std::printf("%s\n", S::kName);
        else
          std::printf("%-10s %-12s state %2d  control %d\n", S::kName, S::kLabel, S::kStateDim,
                      S::kControlDim);
        return 0;
      });
  });
}

}  // namespace

const Registrar registrar(15, register_systems);

}  // namespace mpcmpnet::cli
