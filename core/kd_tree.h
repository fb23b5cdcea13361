// A static k-d tree over 3D points for ball and nearest-neighbour queries: the neighbour search of
// the SLIM fitter (paper 002 section 2) and of anything else that queries a point cloud many times.
// Built once in O(n log n); queries are const and may run concurrently from many threads.
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

namespace isopoint {

class KdTree {
 public:
  KdTree() = default;
  /// Builds the tree over `points` (copied); indices in query answers refer to this vector.
  explicit KdTree(const std::vector<glm::vec3>& points);
  /// Builds the tree over `points` (copied); indices in query answers refer to this vector.
  explicit KdTree(const std::vector<glm::dvec3>& points);

  [[nodiscard]] std::size_t size() const { return points_.size(); }
  /// Clears `out` and fills it with the indices of all points p with |p - x| <= r, in no particular order.
  void radius(const glm::dvec3& x, double r, std::vector<std::uint32_t>& out) const;
  /// Clears `out` and fills it with the indices of the min(k, size()) points nearest to x, nearest first.
  void nearest(const glm::dvec3& x, int k, std::vector<std::uint32_t>& out) const;

 private:
  void build(std::vector<glm::dvec3> points);
  void radius(std::size_t lo, std::size_t hi, const glm::dvec3& x, double r2, std::vector<std::uint32_t>& out) const;
  void nearest(std::size_t lo, std::size_t hi, const glm::dvec3& x, std::size_t k,
               std::vector<std::pair<double, std::uint32_t>>& heap) const;

  // Implicit balanced layout: the node of range [lo, hi) splits at mid = (lo + hi) / 2 along
  // axis_[mid]; [lo, mid) lies at or below points_[mid] on that axis, (mid, hi) at or above.
  std::vector<glm::dvec3> points_;    // in tree order
  std::vector<std::uint32_t> index_;  // the caller's index of points_[i]
  std::vector<std::uint8_t> axis_;
};

}  // namespace isopoint
