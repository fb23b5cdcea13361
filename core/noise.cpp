#include "core/noise.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/huge_pages.h"

namespace isopoint {

namespace {

// Stencil 0: the residual of a voxel against the mean of its six neighbours (variance
// sigma^2 (1 + 1/6) under white noise). Stencils 1-3: its difference to the next voxel along x, y
// or z, scaled to the same variance under white noise (2 sigma^2 before).
double residualAt(const Grid& grid, int i, int j, int k, int stencil) {
  if (stencil == 0) {
    const double mean6 = (double(grid.at(i - 1, j, k)) + grid.at(i + 1, j, k) + grid.at(i, j - 1, k) +
                          grid.at(i, j + 1, k) + grid.at(i, j, k - 1) + grid.at(i, j, k + 1)) / 6.0;
    return grid.at(i, j, k) - mean6;
  }
  const double next = stencil == 1 ? grid.at(i + 1, j, k) : stencil == 2 ? grid.at(i, j + 1, k) : grid.at(i, j, k + 1);
  return (next - double(grid.at(i, j, k))) * std::sqrt(7.0 / 12.0);
}

// 1.4826 MAD / sqrt(7/6) of one stencil's residuals over at most maxSamples interior voxels (a
// regular stride).
double madDeviation(const Grid& grid, std::size_t maxSamples, int stencil) {
  const glm::ivec3 d = grid.dims;
  const int m = 2, lag = 1;
  if (d.x <= m || d.y <= m || d.z <= m) return 0.0;
  const std::size_t interior = std::size_t(d.x - m) * std::size_t(d.y - m) * std::size_t(d.z - m);
  const std::size_t stride = std::max<std::size_t>(1, interior / std::max<std::size_t>(maxSamples, 1));
  // Sample s is interior voxel s * stride in x-fastest order, as a scan with a per-voxel modulo
  // would pick them; the order of the residuals does not change their medians.
  const std::size_t samples = (interior + stride - 1) / stride;
  const std::size_t rowLen = std::size_t(d.x - m), sliceLen = rowLen * std::size_t(d.y - m);
  std::vector<double> residual;
  reserveHugePages(residual, samples);
  residual.resize(samples);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, samples, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t s = r.begin(); s < r.end(); ++s) {
      const std::size_t n = s * stride;
      const int i = lag + int(n % rowLen), j = lag + int(n % sliceLen / rowLen), k = lag + int(n / sliceLen);
      residual[s] = residualAt(grid, i, j, k, stencil);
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

}  // namespace

double estimateNoise(const Grid& grid, std::size_t maxSamples) { return madDeviation(grid, maxSamples, 0); }

NoiseEstimate estimateNoiseAndStructure(const Grid& grid, std::size_t maxSamples) {
  NoiseEstimate e;
  e.deviation = madDeviation(grid, maxSamples, 0);
  for (int axis = 1; axis <= 3; ++axis) e.differenceDeviation = std::max(e.differenceDeviation, madDeviation(grid, maxSamples / 3, axis));
  return e;
}

double profileSharpness(const Grid& grid, double iso, std::size_t maxSamples) {
  const glm::ivec3 d = grid.dims;
  if (d.x < 4 || d.y < 4 || d.z < 4) return 0.0;
  const std::size_t interior = std::size_t(d.x - 3) * std::size_t(d.y - 3) * std::size_t(d.z - 3);
  const std::size_t stride = std::max<std::size_t>(1, interior / std::max<std::size_t>(maxSamples, 1));
  const std::size_t samples = (interior + stride - 1) / stride;
  const std::size_t rowLen = std::size_t(d.x - 3), sliceLen = rowLen * std::size_t(d.y - 3);
  std::vector<double> ratio(samples, -1.0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, samples, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t s = r.begin(); s < r.end(); ++s) {
      const std::size_t n = s * stride;
      const glm::ivec3 v(1 + int(n % rowLen), 1 + int(n % sliceLen / rowLen), 1 + int(n / sliceLen));
      const double f0 = grid.at(v.x, v.y, v.z);
      double jump[3];
      int axis = 0;
      for (int a = 0; a < 3; ++a) {
        glm::ivec3 u = v;
        ++u[a];
        jump[a] = double(grid.at(u.x, u.y, u.z)) - f0;
        if (std::abs(jump[a]) > std::abs(jump[axis])) axis = a;
      }
      glm::ivec3 up = v, before = v, after = v;
      ++up[axis];
      --before[axis];
      after[axis] += 2;
      const double f1 = grid.at(up.x, up.y, up.z);
      if (!((f0 < iso) != (f1 < iso))) continue;
      const double lo = std::abs(f0 - double(grid.at(before.x, before.y, before.z)));
      const double hi = std::abs(double(grid.at(after.x, after.y, after.z)) - f1);
      const double centre = std::abs(f1 - f0);
      if (std::isfinite(lo + hi + centre) && centre > 0.0) ratio[s] = centre / (centre + lo + hi);
    }
  });
  ratio.erase(std::remove_if(ratio.begin(), ratio.end(), [](double x) { return !(x >= 0.0); }), ratio.end());
  if (ratio.empty()) return 0.0;
  auto mid = ratio.begin() + std::ptrdiff_t(ratio.size() / 2);
  std::nth_element(ratio.begin(), mid, ratio.end());
  return *mid;
}

}  // namespace isopoint
