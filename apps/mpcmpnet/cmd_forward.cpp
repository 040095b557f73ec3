// In `mpcmpnet` (no libtorch) the commands that need libtorch — train, export, nn-bench — run
// in `mpcmpnet-torch`, the same program linked with libtorch, installed beside this one. So
// planning, rendering and benchmarking start without loading libtorch and the ~290 libraries
// it pulls in (docs/ARCHITECTURE.md, "Two programs").
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>

#include "commands.hpp"

namespace mpcmpnet::cli {

namespace {

struct Forwarded {
  const char* name;
  const char* description;
};
constexpr Forwarded kForwarded[] = {
    {"train",
     "Train the encoder + generator and the discriminator on an expert dataset (runs "
     "mpcmpnet-torch)"},
    {"export",
     "Write a model as a TorchScript module, or a libtorch model as a model folder (runs "
     "mpcmpnet-torch)"},
    {"nn-bench", ""},
};

void forward(int argc, char** argv) {
  if (argc < 2) return;
  bool ours = false;
  for (const Forwarded& f : kForwarded) ours |= std::strcmp(argv[1], f.name) == 0;
  if (!ours) return;
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  const std::string torch = (self.parent_path() / "mpcmpnet-torch").string();
  ::execv(torch.c_str(), argv);
  std::fprintf(stderr,
               "mpcmpnet: error: %s needs mpcmpnet-torch (these commands linked with "
               "libtorch), which cannot run from %s: %s\n",
               argv[1], torch.c_str(), std::strerror(errno));
  std::exit(2);
}

void register_forwarded(CLI::App& app) {
  for (const Forwarded& f : kForwarded) {
    auto* c = app.add_subcommand(f.name, f.description);
    if (*f.description == 0) c->group("");  // hidden, as in mpcmpnet-torch
    c->allow_extras();
  }
}

const Registrar registrar(110, register_forwarded);
const bool kHooked = (before_parse = &forward, true);

}  // namespace

}  // namespace mpcmpnet::cli
