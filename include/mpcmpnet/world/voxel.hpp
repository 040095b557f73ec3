#pragma once
// Exact rasterisation of obstacles into coverage fractions over a system's fixed workspace
// (docs/SYSTEMS.md, Voxel grids). 2-D grids are [nx][ny] (index [ix][iy], x then y), 3-D grids
// [nx][ny][nz]; cell (ix, iy) spans [x0 + ix·hx, x0 + (ix+1)·hx] × [y0 + iy·hy, …]. Overlapping
// obstacles count once.
#include <array>
#include <vector>

#include "mpcmpnet/world/world.hpp"

namespace mpcmpnet {

struct VoxelSpec {
  int dim = 2;
  std::array<int, 3> cells{32, 32, 1};
  std::array<double, 3> lo{0, 0, 0};
  std::array<double, 3> hi{0, 0, 0};
};

VoxelSpec voxel_spec_for(const std::string& system);
// Row-major values, size = product of the cells of the used dimensions.
std::vector<float> voxelize(const World& w, const VoxelSpec& spec);
std::vector<std::size_t> voxel_shape(const VoxelSpec& spec);

}  // namespace mpcmpnet
