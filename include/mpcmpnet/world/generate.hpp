#pragma once
// The standard worlds (docs/DATA.md): 12 per system (ids 0–9 seen, 10–11 unseen); and the
// held-out family: 20 more per system (ids 100–119) drawn by the same rules from a seed that
// nothing else uses. The held-out worlds are for final reporting only: no training, tuning or
// model selection looks at them (docs/DATA.md, "The held-out family").
#include <cstdint>
#include <string>
#include <vector>

#include "mpcmpnet/world/world.hpp"

namespace mpcmpnet {

inline constexpr const char* kWorldGeneratorVersion = "mpcmpnet-worlds-v1";
inline constexpr std::uint64_t kDefaultWorldSeed = 20201012;  // the paper's arXiv month
inline constexpr int kSeenWorlds = 10;
inline constexpr int kWorldsPerSystem = 12;
inline constexpr std::uint64_t kHeldoutWorldSeed = 20261219;  // first used for this family
inline constexpr int kHeldoutFirstWorldId = 100;
inline constexpr int kHeldoutWorlds = 20;

inline bool is_heldout_world_id(int id) {
  return id >= kHeldoutFirstWorldId && id < kHeldoutFirstWorldId + kHeldoutWorlds;
}

// One world by the system's rule; deterministic in (system, id, seed). Ids 0–11 are standard
// (the quadrotor's from the original study, whatever the seed), 100–119 held-out (every system
// by its rule, the quadrotor's too).
World generate_world(const std::string& system, int id, std::uint64_t seed = kDefaultWorldSeed);
// All 12; the quadrotor set comes from the original study (embedded quadrotor_worlds.json).
std::vector<World> generate_standard_worlds(const std::string& system,
                                            std::uint64_t seed = kDefaultWorldSeed);
// The 20 held-out worlds, ids 100–119, split "heldout".
std::vector<World> generate_heldout_worlds(const std::string& system,
                                           std::uint64_t seed = kHeldoutWorldSeed);

}  // namespace mpcmpnet
