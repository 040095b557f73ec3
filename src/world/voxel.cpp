#include "mpcmpnet/world/voxel.hpp"

#include <algorithm>

#include "mpcmpnet/systems/registry.hpp"

namespace mpcmpnet {

VoxelSpec voxel_spec_for(const std::string& system) {
  return visit_system(system, [](auto s) {
    using S = decltype(s);
    VoxelSpec v;
    v.dim = S::kWorkspaceDim;
    v.cells = S::kVoxelCells;
    v.lo = S::kWorkspaceLo;
    v.hi = S::kWorkspaceHi;
    return v;
  });
}

std::vector<std::size_t> voxel_shape(const VoxelSpec& spec) {
  std::vector<std::size_t> shape;
  for (int i = 0; i < spec.dim; ++i) shape.push_back(static_cast<std::size_t>(spec.cells[i]));
  return shape;
}

namespace {

// Exact measure of the union of boxes (already clipped to `cell`) by coordinate compression:
// overlapping obstacles are counted once.
double union_measure(const std::vector<Box>& parts, int dim) {
  if (parts.empty()) return 0.0;
  if (parts.size() == 1) {
    double m = 1;
    for (int i = 0; i < dim; ++i) m *= parts[0].hi[i] - parts[0].lo[i];
    return m;
  }
  std::vector<double> cuts[3];
  for (int i = 0; i < dim; ++i) {
    for (const Box& b : parts) {
      cuts[i].push_back(b.lo[i]);
      cuts[i].push_back(b.hi[i]);
    }
    std::sort(cuts[i].begin(), cuts[i].end());
    cuts[i].erase(std::unique(cuts[i].begin(), cuts[i].end()), cuts[i].end());
  }
  if (dim == 2) cuts[2] = {0.0, 1.0};
  double total = 0;
  for (std::size_t a = 0; a + 1 < cuts[0].size(); ++a)
    for (std::size_t b = 0; b + 1 < cuts[1].size(); ++b)
      for (std::size_t c = 0; c + 1 < cuts[2].size(); ++c) {
        const double mx = 0.5 * (cuts[0][a] + cuts[0][a + 1]);
        const double my = 0.5 * (cuts[1][b] + cuts[1][b + 1]);
        const double mz = 0.5 * (cuts[2][c] + cuts[2][c + 1]);
        for (const Box& p : parts) {
          if (mx >= p.lo[0] && mx <= p.hi[0] && my >= p.lo[1] && my <= p.hi[1] &&
              (dim == 2 || (mz >= p.lo[2] && mz <= p.hi[2]))) {
            double m = (cuts[0][a + 1] - cuts[0][a]) * (cuts[1][b + 1] - cuts[1][b]);
            if (dim == 3) m *= cuts[2][c + 1] - cuts[2][c];
            total += m;
            break;
          }
        }
      }
  return total;
}

}  // namespace

std::vector<float> voxelize(const World& w, const VoxelSpec& spec) {
  const int nx = spec.cells[0], ny = spec.cells[1], nz = spec.dim == 3 ? spec.cells[2] : 1;
  double h[3];
  for (int i = 0; i < 3; ++i) h[i] = i < spec.dim ? (spec.hi[i] - spec.lo[i]) / spec.cells[i] : 1.0;
  const double cell_measure = spec.dim == 3 ? h[0] * h[1] * h[2] : h[0] * h[1];
  std::vector<float> grid(static_cast<std::size_t>(nx) * ny * nz, 0.0f);
  std::vector<Box> parts;
  for (int ix = 0; ix < nx; ++ix)
    for (int iy = 0; iy < ny; ++iy)
      for (int iz = 0; iz < nz; ++iz) {
        Box cell;
        const int idx[3] = {ix, iy, iz};
        for (int i = 0; i < spec.dim; ++i) {
          cell.lo[i] = spec.lo[i] + idx[i] * h[i];
          cell.hi[i] = spec.lo[i] + (idx[i] + 1) * h[i];
        }
        parts.clear();
        for (const Box& b : w.boxes) {
          Box c;
          bool nonempty = true;
          for (int i = 0; i < spec.dim; ++i) {
            c.lo[i] = std::max(b.lo[i], cell.lo[i]);
            c.hi[i] = std::min(b.hi[i], cell.hi[i]);
            if (c.hi[i] <= c.lo[i]) nonempty = false;
          }
          if (nonempty) parts.push_back(c);
        }
        const double frac = std::min(1.0, union_measure(parts, spec.dim) / cell_measure);
        grid[(static_cast<std::size_t>(ix) * ny + iy) * nz + iz] = static_cast<float>(frac);
      }
  return grid;
}

}  // namespace mpcmpnet
