#include "core/point_cloud.h"

#include "core/kd_tree.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <unordered_map>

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

PointCloud thinPoints(const PointCloud& cloud, double spacing) {
  if (!(spacing > 0.0) || cloud.size() < 2) return cloud;
  // A hash of cells of side `spacing`: a kept point within `spacing` lies in the 27 cells around.
  const Bounds box = cloud.bounds();
  const glm::dvec3 extent = (box.hi - box.lo) / spacing + 1.0;
  if (!(extent.x * extent.y * extent.z < 9e18)) throw std::invalid_argument("the thinning spacing is too small for the cloud's extent");
  const auto key = [&](const glm::ivec3& c) {
    return (std::uint64_t(c.z) * std::uint64_t(extent.y + 1) + std::uint64_t(c.y)) * std::uint64_t(extent.x + 1) + std::uint64_t(c.x);
  };
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> kept;
  PointCloud out;
  out.valueName = cloud.valueName;
  out.truth = cloud.truth;
  const double s2 = spacing * spacing;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const glm::dvec3 p(cloud.positions[i]);
    const glm::ivec3 c = glm::ivec3(glm::floor((p - box.lo) / spacing));
    bool near = false;
    for (int dz = -1; dz <= 1 && !near; ++dz)
      for (int dy = -1; dy <= 1 && !near; ++dy)
        for (int dx = -1; dx <= 1 && !near; ++dx) {
          const glm::ivec3 n = c + glm::ivec3(dx, dy, dz);
          if (glm::any(glm::lessThan(n, glm::ivec3(0)))) continue;
          const auto it = kept.find(key(n));
          if (it == kept.end()) continue;
          for (const std::uint32_t k : it->second) {
            const glm::dvec3 d = glm::dvec3(out.positions[k]) - p;
            if (glm::dot(d, d) < s2) {
              near = true;
              break;
            }
          }
        }
    if (near) continue;
    kept[key(c)].push_back(std::uint32_t(out.positions.size()));
    out.positions.push_back(cloud.positions[i]);
    if (cloud.hasNormals()) out.normals.push_back(cloud.normals[i]);
    if (cloud.hasValues()) out.values.push_back(cloud.values[i]);
  }
  return out;
}

}  // namespace isopoint
