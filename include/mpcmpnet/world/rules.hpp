#pragma once
// Helpers for the systems' world rules (each system's sample_obstacles; docs/SYSTEMS.md,
// Worlds): rejection sampling of obstacle centres with a minimum spacing.
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "mpcmpnet/core/error.hpp"

namespace mpcmpnet {

using ObstacleCenter = std::array<double, 3>;  // z = 0 in 2-D worlds

inline bool near_any(const std::vector<ObstacleCenter>& cs, const ObstacleCenter& c,
                     double min_dist) {
  for (const ObstacleCenter& o : cs)
    if (std::hypot(o[0] - c[0], o[1] - c[1], o[2] - c[2]) < min_dist) return true;
  return false;
}

// `count` centres drawn one after another by `draw` (which may return false to reject a draw
// for a reason of its own), each at least `min_dist` from the earlier ones. A rule that keeps
// failing is an error, not a hang.
template <class Draw>
std::vector<ObstacleCenter> draw_spaced_obstacles(int count, double min_dist, const char* system,
                                                  Draw&& draw) {
  constexpr int kMaxTries = 100000;
  std::vector<ObstacleCenter> cs;
  while (static_cast<int>(cs.size()) < count) {
    int tries = 0;
    while (true) {
      if (++tries > kMaxTries)
        fail("worlds generate", std::string(system) + " obstacle rule did not converge");
      ObstacleCenter c{0, 0, 0};
      if (!draw(static_cast<int>(cs.size()), c)) continue;
      if (near_any(cs, c, min_dist)) continue;
      cs.push_back(c);
      break;
    }
  }
  return cs;
}

}  // namespace mpcmpnet
