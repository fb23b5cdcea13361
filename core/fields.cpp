#include "core/fields.h"

#include <algorithm>
#include <cmath>

#include <tbb/parallel_for.h>

namespace isopoint {

std::vector<glm::vec3> sobelGradient(const Grid& grid) {
  std::vector<glm::vec3> out(grid.voxelCount());
  const glm::ivec3 n = grid.dims;
  const double smooth[3] = {0.25, 0.5, 0.25};
  tbb::parallel_for(0, n.z, [&](int k) {
    for (int j = 0; j < n.y; ++j)
      for (int i = 0; i < n.x; ++i) {
        glm::dvec3 g(0.0);
        for (int b = -1; b <= 1; ++b)
          for (int a = -1; a <= 1; ++a) {
            double w = smooth[a + 1] * smooth[b + 1];
            g.x += w * (grid.atClamped(i + 1, j + a, k + b) - grid.atClamped(i - 1, j + a, k + b));
            g.y += w * (grid.atClamped(i + a, j + 1, k + b) - grid.atClamped(i + a, j - 1, k + b));
            g.z += w * (grid.atClamped(i + a, j + b, k + 1) - grid.atClamped(i + a, j + b, k - 1));
          }
        // A one-sided border difference spans one voxel, not two.
        glm::dvec3 span(i == 0 || i == n.x - 1 ? 1 : 2, j == 0 || j == n.y - 1 ? 1 : 2, k == 0 || k == n.z - 1 ? 1 : 2);
        if (n.x == 1) span.x = 1e300;
        if (n.y == 1) span.y = 1e300;
        if (n.z == 1) span.z = 1e300;
        out[grid.index(i, j, k)] = glm::vec3(g / (span * grid.spacing));
      }
  });
  return out;
}

double maxGradientNorm(const std::vector<glm::vec3>& gradient) {
  double m = 0.0;
  for (const glm::vec3& g : gradient) m = std::max(m, double(glm::length(g)));
  return m;
}

Grid binomialSmooth(const Grid& grid) {
  Grid out = grid;
  std::vector<float> tmp(grid.values.size());
  const float w[3] = {0.25f, 0.5f, 0.25f};
  const glm::ivec3 n = grid.dims;
  for (int axis = 0; axis < 3; ++axis) {
    const std::vector<float>& src = axis == 0 ? grid.values : out.values;
    tbb::parallel_for(0, n.z, [&](int k) {
      for (int j = 0; j < n.y; ++j)
        for (int i = 0; i < n.x; ++i) {
          float s = 0;
          for (int d = -1; d <= 1; ++d) {
            glm::ivec3 v(i, j, k);
            v[axis] = std::clamp(v[axis] + d, 0, n[axis] - 1);
            s += w[d + 1] * src[grid.index(v.x, v.y, v.z)];
          }
          tmp[grid.index(i, j, k)] = s;
        }
    });
    out.values.swap(tmp);
  }
  return out;
}

double otsuThreshold(const Grid& grid) {
  auto [lo, hi] = finiteRange(grid.values);
  if (!(hi > lo)) return lo;
  const int bins = 256;
  std::vector<double> hist(bins, 0.0);
  for (float v : grid.values)
    if (std::isfinite(v)) hist[std::min(bins - 1, int((v - lo) / (hi - lo) * bins))] += 1;
  double total = 0, sumAll = 0;
  for (int i = 0; i < bins; ++i) {
    total += hist[i];
    sumAll += i * hist[i];
  }
  double wB = 0, sumB = 0, best = -1;
  int bestBin = bins / 2;
  for (int i = 0; i < bins; ++i) {
    wB += hist[i];
    if (wB == 0) continue;
    double wF = total - wB;
    if (wF == 0) break;
    sumB += i * hist[i];
    double mB = sumB / wB, mF = (sumAll - sumB) / wF;
    double between = wB * wF * (mB - mF) * (mB - mF);
    if (between > best) {
      best = between;
      bestBin = i;
    }
  }
  return lo + (bestBin + 1.0) / bins * (hi - lo);
}

}  // namespace isopoint
