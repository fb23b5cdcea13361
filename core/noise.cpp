#include "core/noise.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace isopoint {

double estimateNoise(const Grid& grid, std::size_t maxSamples) {
  const glm::ivec3 d = grid.dims;
  if (d.x < 3 || d.y < 3 || d.z < 3) return 0.0;
  const std::size_t interior = std::size_t(d.x - 2) * std::size_t(d.y - 2) * std::size_t(d.z - 2);
  const std::size_t stride = std::max<std::size_t>(1, interior / std::max<std::size_t>(maxSamples, 1));
  std::vector<double> residual;
  residual.reserve(interior / stride + 1);
  std::size_t n = 0;
  for (int k = 1; k < d.z - 1; ++k)
    for (int j = 1; j < d.y - 1; ++j)
      for (int i = 1; i < d.x - 1; ++i, ++n) {
        if (n % stride) continue;
        double mean6 = (double(grid.at(i - 1, j, k)) + grid.at(i + 1, j, k) + grid.at(i, j - 1, k) +
                        grid.at(i, j + 1, k) + grid.at(i, j, k - 1) + grid.at(i, j, k + 1)) / 6.0;
        double r = grid.at(i, j, k) - mean6;
        if (std::isfinite(r)) residual.push_back(r);
      }
  if (residual.empty()) return 0.0;
  auto median = [](std::vector<double>& v) {
    auto mid = v.begin() + std::ptrdiff_t(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    return *mid;
  };
  double centre = median(residual);
  for (double& r : residual) r = std::abs(r - centre);
  return 1.4826 * median(residual) / std::sqrt(7.0 / 6.0);
}

}  // namespace isopoint
