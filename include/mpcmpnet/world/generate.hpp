#pragma once
// The standard worlds of SPEC §2: 12 per system (ids 0–9 seen, 10–11 unseen).
#include <cstdint>
#include <string>
#include <vector>

#include "mpcmpnet/world/world.hpp"

namespace mpcmpnet {

inline constexpr const char* kWorldGeneratorVersion = "mpcmpnet-worlds-v1";
inline constexpr std::uint64_t kDefaultWorldSeed = 20201012;  // the paper's arXiv month
inline constexpr int kSeenWorlds = 10;
inline constexpr int kWorldsPerSystem = 12;

// One world by the system's rule; deterministic in (system, id, seed).
World generate_world(const std::string& system, int id, std::uint64_t seed = kDefaultWorldSeed);
// All 12; the quadrotor set comes from the original study (embedded quadrotor_worlds.json).
std::vector<World> generate_standard_worlds(const std::string& system,
                                            std::uint64_t seed = kDefaultWorldSeed);

}  // namespace mpcmpnet
