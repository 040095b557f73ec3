// mpcmpnet — kinodynamic motion planning with learned samplers (MPC-MPNet) from one command.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "commands.hpp"
#include "mpcmpnet/core/error.hpp"

namespace mpcmpnet::cli {

int exit_code = 0;
std::string command_line;
void (*before_parse)(int argc, char** argv) = nullptr;

namespace {
std::vector<std::pair<int, RegisterFn>>& registry() {
  static std::vector<std::pair<int, RegisterFn>> r;
  return r;
}
}  // namespace

Registrar::Registrar(int order, RegisterFn fn) {
  registry().emplace_back(order, fn);
}

void register_all(CLI::App& app) {
  auto r = registry();
  std::stable_sort(r.begin(), r.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& [order, fn] : r) fn(app);
}

void parse_shard(const std::string& text, int& k, int& n) {
  if (text.empty()) return;
  const auto slash = text.find('/');
  const auto bad = [&] {
    fail("--shard", "expected k/K with 0 <= k < K, e.g. 0/4 (got '" + text + "')");
  };
  if (slash == std::string::npos) bad();
  try {
    k = static_cast<int>(parse_integer(text.substr(0, slash), "--shard", 0, 9999));
    n = static_cast<int>(parse_integer(text.substr(slash + 1), "--shard", 1, 10000));
  } catch (const Error&) {
    bad();
  }
  if (k >= n) bad();
}

std::vector<double> parse_numbers(const std::string& text, const std::string& what) {
  std::string s = text;
  for (char& c : s)
    if (c == ',' || c == '[' || c == ']') c = ' ';
  std::istringstream in(s);
  std::vector<double> v;
  std::string tok;
  while (in >> tok) {
    std::size_t used = 0;
    double x;
    try {
      x = std::stod(tok, &used);
    } catch (...) {
      used = 0;
    }
    if (used != tok.size()) fail(what, "'" + tok + "' is not a number");
    if (!std::isfinite(x)) fail(what, "'" + tok + "' is not finite");
    v.push_back(x);
  }
  return v;
}

}  // namespace mpcmpnet::cli

namespace {
// Errors are one line: libraries (libtorch) sometimes append stack traces after a newline.
std::string one_line(const char* what) {
  std::string s(what);
  const auto nl = s.find('\n');
  if (nl != std::string::npos) s = s.substr(0, nl);
  while (!s.empty() && (s.back() == ' ' || s.back() == '(')) s.pop_back();
  return s;
}
}  // namespace

int main(int argc, char** argv) {
  if (mpcmpnet::cli::before_parse) mpcmpnet::cli::before_parse(argc, argv);
  CLI::App app{"mpcmpnet: near-optimal kinodynamic motion planning with MPC-MPNet"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "mpcmpnet 0.1.0");
  mpcmpnet::cli::register_all(app);
  for (int i = 0; i < argc; ++i)
    mpcmpnet::cli::command_line += (i ? " " : "") + std::string(i ? argv[i] : "mpcmpnet");
  if (argc > 1 && argv[1][0] != '-') {
    // CLI11 would answer "A subcommand is required"; name the word and the known commands.
    std::string known;
    bool found = false;
    for (const CLI::App* sub : app.get_subcommands({})) {
      found = found || sub->get_name() == argv[1];
      if (!sub->get_group().empty()) known += (known.empty() ? "" : ", ") + sub->get_name();
    }
    if (!found) {
      std::fprintf(stderr, "mpcmpnet: error: unknown command '%s' (known: %s)\n", argv[1],
                   known.c_str());
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "mpcmpnet: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {  // mpcmpnet::Error and anything a library throws
    std::fprintf(stderr, "mpcmpnet: error: %s\n", one_line(e.what()).c_str());
    return 2;
  }
  return mpcmpnet::cli::exit_code;
}
