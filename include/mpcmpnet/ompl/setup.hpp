#pragma once
// Our systems as OMPL control problems, for OMPL users: the same state space (system state plus
// a step counter; distance = the system's metric), one Euler step per propagation, validity,
// goal region and time-to-reach objective the `ompl-sst` baseline plans with
// (src/ompl/ompl_planners.cpp explains each piece). Plan in it with OMPL's planners and with
// MpcMpnetPlanner (ompl/mpnet_planner.hpp) side by side, e.g. in one ompl::tools::Benchmark.
#include <ompl/control/SimpleSetup.h>

#include <cstdint>
#include <vector>

#include "mpcmpnet/world/world.hpp"

namespace mpcmpnet {

// The problem of reaching `goal` from `start` in `world` (copied; the setup owns it). States
// have the system's dimension + 1 (the last component counts integration steps from the start);
// control durations are SST's step range; the objective stops at the first solution. `seed`
// seeds the state and control samplers.
ompl::control::SimpleSetupPtr make_simple_setup(const World& world,
                                                const std::vector<double>& start,
                                                const std::vector<double>& goal,
                                                std::uint64_t seed = 1);

}  // namespace mpcmpnet
