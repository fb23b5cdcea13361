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
  const std::size_t stride = std::max<std::size_t>(1, n / std::max<std::size_t>(samples, 1));
  std::vector<std::uint32_t> queries;
  for (std::size_t i = 0; i < n; i += stride) queries.push_back(std::uint32_t(i));
  const std::size_t q = queries.size();
  auto position = [&](std::size_t i) { return glm::dvec3(cloud.positions[i]); };
  // The neighbours are exact without a tree over every point (that tree held 53 bytes a point at
  // its build, more than the cloud itself). Pass 1 bounds each query's k-th distance from above
  // by its k nearest among a subsample of at most 65 536 points (a k-d tree over those only).
  const std::size_t step = std::max<std::size_t>(1, n / 65536);
  std::vector<glm::dvec3> subset;
  std::vector<std::uint32_t> subsetIndex;
  for (std::size_t i = 0; i < n; i += step) subset.push_back(position(i)), subsetIndex.push_back(std::uint32_t(i));
  const double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> bound(q, kInf);
  {
    const KdTree tree(subset);
    std::vector<std::uint32_t> nearest;
    for (std::size_t a = 0; a < q; ++a) {
      tree.nearest(position(queries[a]), int(k + 1), nearest);
      std::size_t used = 0;
      for (std::uint32_t j : nearest)
        if (subsetIndex[j] != queries[a] && ++used == k) bound[a] = glm::length(subset[j] - position(queries[a]));
    }
  }
  // Pass 2 streams every point once into the k-heaps of the queries whose bound ball holds it,
  // found through a hash of cells of the median bound; a query whose ball spans more than 4096
  // cells (an outlier's) is checked against every point instead. Hash collisions only add
  // candidates, each tested by its distance.
  std::vector<double> finite;
  for (double b : bound)
    if (b > 0.0 && b < kInf) finite.push_back(b);
  double cell = 0.0;
  if (!finite.empty()) {
    std::nth_element(finite.begin(), finite.begin() + long(finite.size() / 2), finite.end());
    cell = finite[finite.size() / 2];
  }
  const glm::dvec3 lo = cloud.bounds().lo;
  auto cellOf = [&](const glm::dvec3& x) { return glm::i64vec3(glm::floor((x - lo) / cell)); };
  auto key = [](const glm::i64vec3& c) {
    return std::uint64_t(c.x & 0x1FFFFF) | (std::uint64_t(c.y & 0x1FFFFF) << 21) | (std::uint64_t(c.z & 0x1FFFFF) << 42);
  };
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> byCell;
  std::vector<std::uint32_t> wide;
  for (std::size_t a = 0; a < q; ++a) {
    if (bound[a] == 0.0) continue;  // k others coincide with it: its mean is 0
    const glm::dvec3 p = position(queries[a]);
    const glm::i64vec3 c0 = cell > 0.0 && bound[a] < kInf ? cellOf(p - bound[a]) : glm::i64vec3(0);
    const glm::i64vec3 c1 = cell > 0.0 && bound[a] < kInf ? cellOf(p + bound[a]) : glm::i64vec3(0);
    const glm::dvec3 span = glm::dvec3(c1 - c0) + 1.0;
    if (!(cell > 0.0) || !(bound[a] < kInf) || span.x * span.y * span.z > 4096.0) {
      wide.push_back(std::uint32_t(a));
      continue;
    }
    for (std::int64_t z = c0.z; z <= c1.z; ++z)
      for (std::int64_t y = c0.y; y <= c1.y; ++y)
        for (std::int64_t x = c0.x; x <= c1.x; ++x) byCell[key({x, y, z})].push_back(std::uint32_t(a));
  }
  std::vector<double> heaps(q * k, kInf);  // each query's k smallest distances, a max-heap
  std::vector<std::size_t> sizes(q, 0);
  auto offer = [&](std::size_t a, std::size_t j) {
    if (j == queries[a]) return;
    const double d = glm::length(position(j) - position(queries[a]));
    if (!(d <= bound[a])) return;
    double* h = &heaps[a * k];
    if (sizes[a] < k) {
      h[sizes[a]++] = d;
      std::push_heap(h, h + sizes[a]);
    } else if (d < h[0]) {
      std::pop_heap(h, h + k);
      h[k - 1] = d;
      std::push_heap(h, h + k);
    }
  };
  for (std::size_t j = 0; j < n; ++j) {
    if (cell > 0.0) {
      const auto it = byCell.find(key(cellOf(position(j))));
      if (it != byCell.end())
        for (std::uint32_t a : it->second) offer(a, j);
    }
    for (std::uint32_t a : wide) offer(a, j);
  }
  double sum = 0.0;
  std::size_t counted = 0;
  for (std::size_t a = 0; a < q; ++a) {
    if (bound[a] == 0.0) {
      ++counted;
      continue;
    }
    if (sizes[a] < k) continue;
    double mean = 0.0;
    for (std::size_t m = 0; m < k; ++m) mean += heaps[a * k + m];
    sum += mean / double(k);
    ++counted;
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
