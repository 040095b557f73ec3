#pragma once
// The generic suite: every typed test runs over all four systems (Crocoddyl-style factory).
#include <gtest/gtest.h>

#include "mpcmpnet/systems/registry.hpp"

using AllSystems =
    ::testing::Types<mpcmpnet::Acrobot, mpcmpnet::CartPole, mpcmpnet::Car, mpcmpnet::Quadrotor>;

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
