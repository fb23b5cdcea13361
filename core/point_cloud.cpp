#include "core/point_cloud.h"

#include "core/kd_tree.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace isopoint {

void Bounds::add(const glm::dvec3& p) {
  if (empty()) {
    lo = hi = p;
    return;
  }
  lo = glm::min(lo, p);
  hi = glm::max(hi, p);
}

Bounds PointCloud::bounds() const {
  Bounds b;
  for (const glm::vec3& p : positions) b.add(glm::dvec3(p));
  return b;
}

double PointCloud::bytesPerPoint() const {
  return double(sizeof(glm::vec3)) + (hasNormals() ? double(sizeof(glm::vec3)) : 0.0) + (hasValues() ? double(sizeof(float)) : 0.0);
}

void validatePointCloud(const PointCloud& c) {
  if (!c.normals.empty() && c.normals.size() != c.positions.size())
    throw std::invalid_argument(std::to_string(c.normals.size()) + " normals for " + std::to_string(c.positions.size()) + " points");
  if (!c.values.empty() && c.values.size() != c.positions.size())
    throw std::invalid_argument(std::to_string(c.values.size()) + " values for " + std::to_string(c.positions.size()) + " points");
  for (std::size_t i = 0; i < c.positions.size(); ++i) {
    const glm::vec3& p = c.positions[i];
    if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)))
      throw std::invalid_argument("point " + std::to_string(i) + " has a non-finite coordinate");
  }
  for (std::size_t i = 0; i < c.normals.size(); ++i) {
    const glm::vec3& n = c.normals[i];
    double len = std::sqrt(double(n.x) * n.x + double(n.y) * n.y + double(n.z) * n.z);
    if (!(std::abs(len - 1.0) <= 1e-3))
      throw std::invalid_argument("normal " + std::to_string(i) + " is not of unit length (" + std::to_string(len) + ")");
  }
}

double meanPointSpacing(const PointCloud& cloud, int kWanted, std::size_t samples) {
  const std::size_t n = cloud.size();
  if (n < 2) return 0.0;
  const std::size_t k = std::min<std::size_t>(std::size_t(std::max(kWanted, 1)), n - 1);
  // A k-d tree: exact neighbours at O(log n) a query whatever the cloud's shape (a uniform grid
  // sized from the box's area degenerates on collinear or planar clouds).
  const KdTree tree(cloud.positions);
  const std::size_t stride = std::max<std::size_t>(1, n / std::max<std::size_t>(samples, 1));
  std::vector<std::uint32_t> nearest;
  double sum = 0.0;
  std::size_t counted = 0;
  for (std::size_t i = 0; i < n; i += stride) {
    const glm::dvec3 p(cloud.positions[i]);
    tree.nearest(p, int(k + 1), nearest);
    double mean = 0.0;
    std::size_t used = 0;
    for (std::uint32_t j : nearest) {
      if (j == i || used == k) continue;
      mean += glm::length(glm::dvec3(cloud.positions[j]) - p);
      ++used;
    }
    if (used == k) {
      sum += mean / double(k);
      ++counted;
    }
  }
  return counted ? sum / double(counted) : 0.0;
}

}  // namespace isopoint
