#pragma once
// Runtime name → system. `visit_system(name, f)` calls f(S{}) with the system's type, so a
// generic template is instantiated once per system and the hot loops stay fully inlined.
#include <string>
#include <string_view>

#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/systems/acrobot.hpp"
#include "mpcmpnet/systems/car.hpp"
#include "mpcmpnet/systems/cartpole.hpp"
#include "mpcmpnet/systems/quadrotor.hpp"
#include "mpcmpnet/systems/system.hpp"

namespace mpcmpnet {

inline constexpr const char* kSystemNames[] = {"acrobot", "cartpole", "car", "quadrotor"};

template <class F>
decltype(auto) visit_system(std::string_view name, F&& f) {
  if (name == Acrobot::kName) return f(Acrobot{});
  if (name == CartPole::kName) return f(CartPole{});
  if (name == Car::kName) return f(Car{});
  if (name == Quadrotor::kName) return f(Quadrotor{});
  fail("", "unknown system '" + std::string(name) +
               "' (expected one of: acrobot, cartpole, car, quadrotor)");
}

inline bool is_known_system(std::string_view name) {
  for (const char* n : kSystemNames)
    if (name == n) return true;
  return false;
}

}  // namespace mpcmpnet
