#pragma once
// The standard worlds (docs/DATA.md): 12 per system (ids 0–9 seen, 10–11 unseen); and families
// drawn by the same rules from seeds that nothing else uses (docs/DATA.md, "World families"):
// - training (ids 1000–1199): more worlds to train on, a few problems each;
// - validation (ids 200–219): for model selection and tuning; never trained on;
// - heldout (ids 100–119): for final reporting only; no training, tuning or model selection
//   looks at them.
#include <cstdint>
#include <string>
#include <string_view>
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

// A family of worlds besides the standard one: its name is also its worlds' split.
struct WorldFamily {
  const char* name;
  int first_id, count;
  std::uint64_t seed;
  bool trained_on;  // false: its problems are test problems only (references to measure on)
};
inline constexpr WorldFamily kWorldFamilies[] = {
    {"heldout", kHeldoutFirstWorldId, kHeldoutWorlds, kHeldoutWorldSeed, false},
    {"validation", 200, 20, 20261220, false},
    {"training", 1000, 200, 20261221, true},
};
// The family holding world `id`, or null for the standard ids (and ids no family has).
inline const WorldFamily* world_family_of_id(int id) {
  for (const WorldFamily& f : kWorldFamilies)
    if (id >= f.first_id && id < f.first_id + f.count) return &f;
  return nullptr;
}
// The family named `name`, or null.
inline const WorldFamily* find_world_family(std::string_view name) {
  for (const WorldFamily& f : kWorldFamilies)
    if (name == f.name) return &f;
  return nullptr;
}
// "heldout, validation, training": for help and error texts.
inline std::string world_family_names() {
  std::string out;
  for (const WorldFamily& f : kWorldFamilies)
    out += (out.empty() ? "" : ", ") + std::string(f.name);
  return out;
}
// Throws Error (naming `flag`) for a name that is not a family.
const WorldFamily& world_family(const std::string& name, const std::string& flag = "--family");

// One world by the system's rule; deterministic in (system, id, seed). Ids 0–11 are standard
// (for a system with kStandardWorldsFromOriginalStudy, the study's, whatever the seed); a
// family's ids are drawn by every system's rule.
World generate_world(const std::string& system, int id, std::uint64_t seed = kDefaultWorldSeed);
// All 12 (the study's set where the system uses it: data/worlds/<system>_source.json, embedded).
std::vector<World> generate_standard_worlds(const std::string& system,
                                            std::uint64_t seed = kDefaultWorldSeed);
// The 20 held-out worlds, ids 100–119, split "heldout".
std::vector<World> generate_heldout_worlds(const std::string& system,
                                           std::uint64_t seed = kHeldoutWorldSeed);
// A family's worlds (seed 0: the family's own), split = the family's name.
std::vector<World> generate_family_worlds(const std::string& system, const WorldFamily& family,
                                          std::uint64_t seed = 0);

}  // namespace mpcmpnet
