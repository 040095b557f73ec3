#pragma once
// The generic suite: every typed test runs over every registered system (Crocoddyl-style
// factory), the list taken from the registry's one type list.
#include <gtest/gtest.h>

#include "mpcmpnet/systems/registry.hpp"

template <class List>
struct AsTestTypes;
template <class... S>
struct AsTestTypes<mpcmpnet::SystemList<S...>> {
  using type = ::testing::Types<S...>;
};
using AllSystems = AsTestTypes<mpcmpnet::Systems>::type;

struct SystemNames {
  template <class S>
  static std::string GetName(int) {
    return S::kName;
  }
};

// An obstacle-free world for system S.
template <class S>
mpcmpnet::World empty_world() {
  return mpcmpnet::make_world(S::kName, 1.0, {});
}
