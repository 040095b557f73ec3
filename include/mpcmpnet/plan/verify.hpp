#pragma once
// Replays a plan through the dynamics and checks it (mpcmpnet verify).
#include <string>

#include "mpcmpnet/plan/plan.hpp"

namespace mpcmpnet {

// Recorded segment-end states must match the replay to this (per component, angles wrapped).
inline constexpr double kVerifyStateTolerance = 1e-6;

struct VerifyResult {
  bool valid = false;
  std::string message;  // "ok …" or which segment failed and why
  double replay_cost = 0;
  double final_distance = 0;
};

VerifyResult verify_plan(const Plan& p);

}  // namespace mpcmpnet
