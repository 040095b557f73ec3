#pragma once
// Each subcommand lives in its own file and registers itself on the root CLI11 app.
#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace mpcmpnet::cli {

// Exit code of the command that ran (verify sets 1 for an invalid plan, plan for a failure).
extern int exit_code;
// The command line as typed (for records such as a bench suite's suite.json).
extern std::string command_line;

// Subcommands register themselves: a file defines `static const Registrar reg(order, fn);` and
// main() adds every registered subcommand in `order`, so new commands need no edit elsewhere.
using RegisterFn = void (*)(CLI::App&);
struct Registrar {
  Registrar(int order, RegisterFn fn);
};
void register_all(CLI::App& app);

// "1,2,3" or "1 2 3" → numbers; `what` names the flag in errors.
std::vector<double> parse_numbers(const std::string& text, const std::string& what);

}  // namespace mpcmpnet::cli
