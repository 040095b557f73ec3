#pragma once
// Runtime name → system. `visit_system(name, f)` calls f(S{}) with the system's type, so a
// generic template is instantiated once per system and the hot loops stay fully inlined.
#include <algorithm>
#include <array>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/systems/acrobot.hpp"
#include "mpcmpnet/systems/car.hpp"
#include "mpcmpnet/systems/cartpole.hpp"
#include "mpcmpnet/systems/dyncar.hpp"
#include "mpcmpnet/systems/quadrotor.hpp"
#include "mpcmpnet/systems/system.hpp"

namespace mpcmpnet {

// The one list of systems. Appending keeps every earlier system's world seeds (they derive
// from the position in this list); everything else here is derived from it.
template <class... S>
struct SystemList {};
using Systems = SystemList<Acrobot, CartPole, Car, Quadrotor, DynCar>;

namespace detail {
template <class First, class... Rest>
First first_system(SystemList<First, Rest...>);
}  // namespace detail

// Any one registered system, for what is the same for all of them (e.g. the planners' keys).
using AnySystem = decltype(detail::first_system(Systems{}));

namespace detail {
template <class... S>
constexpr auto system_names(SystemList<S...>) {
  return std::array<const char*, sizeof...(S)>{S::kName...};
}
}  // namespace detail

inline constexpr auto kSystemNames = detail::system_names(Systems{});

// "acrobot, cartpole, car, quadrotor": for help and error texts.
inline std::string system_names_text() {
  std::string out;
  for (const char* n : kSystemNames) out += (out.empty() ? "" : ", ") + std::string(n);
  return out;
}

namespace detail {
template <class F, class First, class... Rest>
decltype(auto) visit_in(std::string_view name, F&& f, SystemList<First, Rest...>) {
  if (name == First::kName) return f(First{});
  if constexpr (sizeof...(Rest) > 0)
    return visit_in(name, std::forward<F>(f), SystemList<Rest...>{});
  else
    fail("", "unknown system '" + std::string(name) + "' (expected one of: " + system_names_text() +
                 ")");
}
}  // namespace detail

template <class F>
decltype(auto) visit_system(std::string_view name, F&& f) {
  return detail::visit_in(name, std::forward<F>(f), Systems{});
}

inline bool is_known_system(std::string_view name) {
  for (const char* n : kSystemNames)
    if (name == n) return true;
  return false;
}

inline BenchmarkProtocol benchmark_protocol(std::string_view system) {
  return visit_system(system, [](auto s) { return decltype(s)::kBenchmark; });
}

// "cart-pole" for "cartpole": the name tables and pictures show.
inline std::string system_label(std::string_view system) {
  return visit_system(system, [](auto s) { return std::string(decltype(s)::kLabel); });
}

// Every system in the order of the original study's table columns, then those it did not have.
inline std::vector<std::string> systems_in_study_order() {
  std::vector<std::string> v(kSystemNames.begin(), kSystemNames.end());
  const auto column = [](const std::string& s) {
    const int c = benchmark_protocol(s).study_table_column;
    return c < 0 ? 1 << 20 : c;
  };
  std::stable_sort(v.begin(), v.end(), [&](const std::string& a, const std::string& b) {
    return column(a) < column(b);
  });
  return v;
}

}  // namespace mpcmpnet
