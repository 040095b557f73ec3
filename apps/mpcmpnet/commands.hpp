#pragma once
// Each subcommand lives in its own file and registers itself on the root CLI11 app.
#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace mpcmpnet::cli {

// Exit code of the command that ran (verify sets 1 for an invalid plan, plan for a failure).
extern int exit_code;

void register_worlds(CLI::App& app);
void register_problems(CLI::App& app);
void register_simulate(CLI::App& app);
void register_verify(CLI::App& app);
void register_render(CLI::App& app);
void register_demo(CLI::App& app);

// "1,2,3" or "1 2 3" → numbers; `what` names the flag in errors.
std::vector<double> parse_numbers(const std::string& text, const std::string& what);

}  // namespace mpcmpnet::cli
