#include "core/slim_sampler.h"

#include <cmath>

namespace isopoint {

PointCloud orientedSamples(const CellFitTable& table, const PssVolume& volume) {
  PointCloud cloud;
  const std::size_t count = table.fits.size() / 3;
  cloud.positions.reserve(count);
  cloud.normals.reserve(count);
  const Grid& g = volume.grid;
  for (std::size_t f = 0; f < count; ++f) {
    const glm::vec3 q(table.fits[3 * f]), n(table.fits[3 * f + 1]);
    const float len = glm::length(n);
    if (!(len > 0.0f) || !std::isfinite(q.x + q.y + q.z)) continue;
    // The trilinear gradient at q says which side is brighter.
    const glm::dvec3 idx = glm::clamp(g.toIndex(glm::dvec3(q)), glm::dvec3(0.0), glm::dvec3(g.dims - 1));
    glm::dvec3 grad(0.0);
    for (int a = 0; a < 3; ++a)
      grad[a] = trilinearAt(g.dims, idx, [&](int i, int j, int k) { return double(volume.gradient.at(g, i, j, k)[a]); });
    const float side = glm::dot(glm::dvec3(n), grad) > 0.0 ? -1.0f : 1.0f;
    cloud.positions.push_back(q);
    cloud.normals.push_back(side * n / len);
  }
  cloud.truth = g.truth;
  return cloud;
}

}  // namespace isopoint
