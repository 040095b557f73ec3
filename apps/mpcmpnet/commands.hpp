#pragma once
// Each subcommand lives in its own file and registers itself on the root CLI11 app.
#include <CLI/CLI.hpp>

#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include "mpcmpnet/core/checked.hpp"
#include "mpcmpnet/core/error.hpp"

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
// Runs before the command line is parsed (null: nothing); `mpcmpnet` hands the commands that
// need libtorch to `mpcmpnet-torch` here (cmd_forward.cpp).
extern void (*before_parse)(int argc, char** argv);

// A numeric flag checked by the shared validation layer (core/checked.hpp): the value must be a
// number of T's kind (whole for integers) in [lo, hi], or the flag fails with one line naming
// it ("--count: must be a whole number in [1, 1000000] (got 2e+09)").
template <class T>
CLI::Option* add_number(CLI::App* c, const std::string& name, T& var, const std::string& desc,
                        double lo, double hi) {
  static_assert(std::is_arithmetic_v<T> && !std::is_same_v<T, bool>);
  CLI::Validator check(
      [lo, hi](std::string& text) -> std::string {
        try {
          if constexpr (std::is_integral_v<T>) {
            const std::int64_t n =
                json_field<T>(Json(parse_integer(text, "", INT64_MIN, INT64_MAX)), "", lo, hi);
            text = std::to_string(n);  // "1e6" → "1000000", which CLI11 converts
          } else {
            parse_real(text, "", lo, hi);
          }
        } catch (const Error& e) {
          return e.what();
        }
        return {};
      },
      "", "");
  return c->add_option(name, var, desc)->check(check);
}

// "k/K" of a --shard flag (this job's share: every K-th item from the k-th); "" leaves k and n.
void parse_shard(const std::string& text, int& k, int& n);

// "1,2,3" or "1 2 3" → numbers; `what` names the flag in errors.
std::vector<double> parse_numbers(const std::string& text, const std::string& what);

}  // namespace mpcmpnet::cli
