#include "core/noise.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/huge_pages.h"

namespace isopoint {

double estimateNoise(const Grid& grid, std::size_t maxSamples) {
  const glm::ivec3 d = grid.dims;
  if (d.x < 3 || d.y < 3 || d.z < 3) return 0.0;
  const std::size_t interior = std::size_t(d.x - 2) * std::size_t(d.y - 2) * std::size_t(d.z - 2);
  const std::size_t stride = std::max<std::size_t>(1, interior / std::max<std::size_t>(maxSamples, 1));
  // Sample s is interior voxel s * stride in x-fastest order, as a scan with a per-voxel modulo
  // would pick them; the order of the residuals does not change their medians.
  const std::size_t samples = (interior + stride - 1) / stride;
  const std::size_t rowLen = std::size_t(d.x - 2), sliceLen = rowLen * std::size_t(d.y - 2);
  std::vector<double> residual;
  reserveHugePages(residual, samples);
  residual.resize(samples);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, samples, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t s = r.begin(); s < r.end(); ++s) {
      const std::size_t n = s * stride;
      const int i = 1 + int(n % rowLen), j = 1 + int(n % sliceLen / rowLen), k = 1 + int(n / sliceLen);
      double mean6 = (double(grid.at(i - 1, j, k)) + grid.at(i + 1, j, k) + grid.at(i, j - 1, k) +
                      grid.at(i, j + 1, k) + grid.at(i, j, k - 1) + grid.at(i, j, k + 1)) / 6.0;
      residual[s] = grid.at(i, j, k) - mean6;
    }
  });
  residual.erase(std::remove_if(residual.begin(), residual.end(), [](double r) { return !std::isfinite(r); }),
                 residual.end());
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
