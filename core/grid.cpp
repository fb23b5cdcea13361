#include "core/grid.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace isopoint {

float Grid::atClamped(int i, int j, int k) const {
  i = std::clamp(i, 0, dims.x - 1);
  j = std::clamp(j, 0, dims.y - 1);
  k = std::clamp(k, 0, dims.z - 1);
  return at(i, j, k);
}

double Grid::trilinear(const glm::dvec3& p) const {
  return trilinearAt(dims, toIndex(p), [this](int i, int j, int k) { return double(at(i, j, k)); });
}

std::pair<double, double> finiteRange(const std::vector<float>& values) {
  double lo = INFINITY, hi = -INFINITY;
  for (float v : values)
    if (std::isfinite(v)) {
      lo = std::min(lo, double(v));
      hi = std::max(hi, double(v));
    }
  if (lo > hi) return {0.0, 0.0};
  return {lo, hi};
}

void validateGrid(const Grid& grid) {
  if (grid.dims.x <= 0 || grid.dims.y <= 0 || grid.dims.z <= 0)
    throw std::invalid_argument("grid dimensions must be positive");
  for (int a = 0; a < 3; ++a)
    if (!(grid.spacing[a] > 0.0) || !std::isfinite(grid.spacing[a]))
      throw std::invalid_argument("voxel spacing must be positive and finite");
  if (grid.values.size() != grid.voxelCount())
    throw std::invalid_argument("value count " + std::to_string(grid.values.size()) +
                                " does not match dimensions (" + std::to_string(grid.voxelCount()) + ")");
}

std::size_t sanitizeNonFinite(Grid& grid) {
  auto [lo, hi] = finiteRange(grid.values);
  std::size_t replaced = 0;
  for (float& v : grid.values) {
    if (std::isfinite(v)) continue;
    v = float(std::isnan(v) ? lo : (v > 0 ? hi : lo));
    ++replaced;
  }
  return replaced;
}

}  // namespace isopoint
