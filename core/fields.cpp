#include "core/fields.h"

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

}  // namespace isopoint
