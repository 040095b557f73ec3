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
// for a reason of its own), each at least `min_dist` from the earlier ones. Early centres can
// leave no room for a later one: then the world starts over, drawing on from the same stream
// (a world that never got stuck is unchanged by this). A rule that keeps failing is an error,
// not a hang.
template <class Draw>
std::vector<ObstacleCenter> draw_spaced_obstacles(int count, double min_dist, const char* system,
                                                  Draw&& draw) {
  constexpr int kMaxTries = 100000, kMaxRestarts = 100;
  std::vector<ObstacleCenter> cs;
  for (int restart = 0; restart <= kMaxRestarts; ++restart) {
    cs.clear();
    bool stuck = false;
    while (!stuck && static_cast<int>(cs.size()) < count) {
      for (int tries = 1;; ++tries) {
        if (tries > kMaxTries) {
          stuck = true;
          break;
        }
        ObstacleCenter c{0, 0, 0};
        if (!draw(static_cast<int>(cs.size()), c)) continue;
        if (near_any(cs, c, min_dist)) continue;
        cs.push_back(c);
        break;
      }
    }
    if (!stuck) return cs;
  }
  fail("worlds generate", std::string(system) + " obstacle rule did not converge");
}

}  // namespace mpcmpnet
