#pragma once
// A world: axis-aligned obstacle squares (2-D) or cubes (3-D) of one side, stored as centres.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "mpcmpnet/core/io.hpp"

namespace mpcmpnet {

struct Box {
  std::array<double, 3> lo{0, 0, 0};
  std::array<double, 3> hi{0, 0, 0};
};

struct World {
  std::string system;                          // registry name of the system it is for
  int dim = 2;                                 // 2 (squares) or 3 (cubes)
  double obstacle_width = 0;                   // side length
  std::vector<std::array<double, 3>> centers;  // z = 0 for 2-D worlds
  std::vector<Box> boxes;                      // derived from centers and width

  // Optional descriptive fields (kept on write; readers ignore what they do not know).
  int id = -1;
  std::string split;  // "seen" / "unseen" / ""
  std::uint64_t seed = 0;
  std::string generator;    // rule version, e.g. "mpcmpnet-worlds-v1"
  std::string source_path;  // where it was read from (not serialised)

  // Recomputes boxes from centers/width; call after editing either.
  void update_boxes();
};

// Builds a world from centres; dim inferred from the system.
World make_world(const std::string& system, double obstacle_width,
                 const std::vector<std::array<double, 3>>& centers);

Json world_to_json(const World& w);
// `where` names the source in error messages (usually the file path).
World world_from_json(const Json& j, const std::string& where);
World load_world(const std::string& path);
// World `id`'s files in a worlds folder, less the extension: "DIR/world_07" (+ ".json",
// ".voxels.npy").
std::string world_base(const std::string& dir, int id);
void save_world(const std::string& path, const World& w);

}  // namespace mpcmpnet
