#include "core/point_cloud.h"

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
  Bounds b = cloud.bounds();
  glm::dvec3 extent = glm::max(b.hi - b.lo, glm::dvec3(1e-12));
  // Cells holding about two points each on a surface: the cell size from the box area over n.
  double area = 2.0 * (extent.x * extent.y + extent.y * extent.z + extent.z * extent.x);
  double cell = std::max(std::sqrt(area / double(n)) * 1.5, 1e-9 * glm::length(extent));
  glm::ivec3 cells = glm::clamp(glm::ivec3(glm::ceil(extent / cell)), glm::ivec3(1), glm::ivec3(1024));
  auto cellOf = [&](const glm::dvec3& p) {
    return glm::clamp(glm::ivec3(glm::floor((p - b.lo) / cell)), glm::ivec3(0), cells - 1);
  };
  auto key = [&](const glm::ivec3& c) {
    return (std::int64_t(c.z) * cells.y + c.y) * std::int64_t(cells.x) + c.x;
  };
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> grid;
  grid.reserve(n);
  for (std::size_t i = 0; i < n; ++i) grid[key(cellOf(glm::dvec3(cloud.positions[i])))].push_back(std::uint32_t(i));
  const std::size_t stride = std::max<std::size_t>(1, n / std::max<std::size_t>(samples, 1));
  double sum = 0.0;
  std::size_t counted = 0;
  for (std::size_t i = 0; i < n; i += stride) {
    const glm::dvec3 p(cloud.positions[i]);
    const glm::ivec3 c = cellOf(p);
    std::vector<double> nearest;  // the k smallest distances so far, a max-heap
    auto kth = [&] { return nearest.size() < k ? std::numeric_limits<double>::infinity() : nearest.front(); };
    // Rings of cells outwards until the k-th nearest found is closer than the ring's inner edge.
    for (int ring = 0; ring <= std::max(cells.x, std::max(cells.y, cells.z)); ++ring) {
      for (int z = c.z - ring; z <= c.z + ring; ++z)
        for (int y = c.y - ring; y <= c.y + ring; ++y)
          for (int x = c.x - ring; x <= c.x + ring; ++x) {
            if (std::max(std::abs(x - c.x), std::max(std::abs(y - c.y), std::abs(z - c.z))) != ring) continue;
            if (x < 0 || y < 0 || z < 0 || x >= cells.x || y >= cells.y || z >= cells.z) continue;
            auto it = grid.find(key({x, y, z}));
            if (it == grid.end()) continue;
            for (std::uint32_t j : it->second) {
              if (j == i) continue;
              double d = glm::length(glm::dvec3(cloud.positions[j]) - p);
              if (d >= kth()) continue;
              if (nearest.size() == k) {
                std::pop_heap(nearest.begin(), nearest.end());
                nearest.pop_back();
              }
              nearest.push_back(d);
              std::push_heap(nearest.begin(), nearest.end());
            }
          }
      if (kth() <= ring * cell) break;
    }
    if (nearest.size() == k) {
      double mean = 0;
      for (double d : nearest) mean += d;
      sum += mean / double(k);
      ++counted;
    }
  }
  return counted ? sum / double(counted) : 0.0;
}

}  // namespace isopoint
