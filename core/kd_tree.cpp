#include "core/kd_tree.h"

#include <algorithm>
#include <limits>
#include <numeric>
#include <stdexcept>

#include <tbb/parallel_invoke.h>

namespace isopoint {

namespace {

// Ranges this small are scanned, not split: a scan of a few points is cheaper than descending.
constexpr std::size_t kBucket = 8;
// Ranges this large build their two halves as parallel tasks.
constexpr std::size_t kParallelBuild = 1 << 14;

void split(const std::vector<glm::dvec3>& p, std::vector<std::uint32_t>& order, std::vector<std::uint8_t>& axis,
           std::size_t lo, std::size_t hi) {
  if (hi - lo <= kBucket) return;
  glm::dvec3 bmin(std::numeric_limits<double>::infinity()), bmax(-std::numeric_limits<double>::infinity());
  for (std::size_t i = lo; i < hi; ++i) bmin = glm::min(bmin, p[order[i]]), bmax = glm::max(bmax, p[order[i]]);
  const glm::dvec3 extent = bmax - bmin;
  const int a = extent.x >= extent.y && extent.x >= extent.z ? 0 : extent.y >= extent.z ? 1 : 2;
  const std::size_t mid = (lo + hi) / 2;
  std::nth_element(order.begin() + std::ptrdiff_t(lo), order.begin() + std::ptrdiff_t(mid), order.begin() + std::ptrdiff_t(hi),
                   [&](std::uint32_t i, std::uint32_t j) { return p[i][a] < p[j][a]; });
  axis[mid] = std::uint8_t(a);
  if (hi - lo >= kParallelBuild)
    tbb::parallel_invoke([&] { split(p, order, axis, lo, mid); }, [&] { split(p, order, axis, mid + 1, hi); });
  else
    split(p, order, axis, lo, mid), split(p, order, axis, mid + 1, hi);
}

}  // namespace

KdTree::KdTree(const std::vector<glm::vec3>& points) { build(std::vector<glm::dvec3>(points.begin(), points.end())); }

KdTree::KdTree(const std::vector<glm::dvec3>& points) { build(points); }

void KdTree::build(std::vector<glm::dvec3> points) {
  if (points.size() > std::numeric_limits<std::uint32_t>::max())
    throw std::invalid_argument("k-d tree: " + std::to_string(points.size()) + " points exceed 32-bit indices");
  index_.resize(points.size());
  std::iota(index_.begin(), index_.end(), 0u);
  axis_.assign(points.size(), 0);
  split(points, index_, axis_, 0, points.size());
  points_.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) points_[i] = points[index_[i]];
}

void KdTree::radius(const glm::dvec3& x, double r, std::vector<std::uint32_t>& out) const {
  out.clear();
  if (r >= 0.0) radius(0, points_.size(), x, r * r, out);
}

void KdTree::radius(std::size_t lo, std::size_t hi, const glm::dvec3& x, double r2, std::vector<std::uint32_t>& out) const {
  while (hi - lo > kBucket) {
    const std::size_t mid = (lo + hi) / 2;
    const glm::dvec3 d = points_[mid] - x;
    if (glm::dot(d, d) <= r2) out.push_back(index_[mid]);
    const double along = x[axis_[mid]] - points_[mid][axis_[mid]];
    // Descend the side x is on; the far side only when the ball crosses the split plane.
    if (along <= 0.0) {
      if (along * along <= r2) radius(mid + 1, hi, x, r2, out);
      hi = mid;
    } else {
      if (along * along <= r2) radius(lo, mid, x, r2, out);
      lo = mid + 1;
    }
  }
  for (std::size_t i = lo; i < hi; ++i) {
    const glm::dvec3 d = points_[i] - x;
    if (glm::dot(d, d) <= r2) out.push_back(index_[i]);
  }
}

void KdTree::nearest(const glm::dvec3& x, int k, std::vector<std::uint32_t>& out) const {
  out.clear();
  const std::size_t want = std::min<std::size_t>(std::size_t(std::max(k, 0)), points_.size());
  if (want == 0) return;
  std::vector<std::pair<double, std::uint32_t>> heap;  // max-heap on squared distance: the k best so far
  heap.reserve(want);
  nearest(0, points_.size(), x, want, heap);
  std::sort_heap(heap.begin(), heap.end());
  for (const auto& [d2, i] : heap) out.push_back(i);
}

void KdTree::nearest(std::size_t lo, std::size_t hi, const glm::dvec3& x, std::size_t k,
                     std::vector<std::pair<double, std::uint32_t>>& heap) const {
  auto offer = [&](std::size_t i) {
    const glm::dvec3 d = points_[i] - x;
    const std::pair<double, std::uint32_t> candidate(glm::dot(d, d), index_[i]);
    if (heap.size() < k) {
      heap.push_back(candidate);
      std::push_heap(heap.begin(), heap.end());
    } else if (candidate < heap.front()) {
      std::pop_heap(heap.begin(), heap.end());
      heap.back() = candidate;
      std::push_heap(heap.begin(), heap.end());
    }
  };
  auto worst = [&] { return heap.size() < k ? std::numeric_limits<double>::infinity() : heap.front().first; };
  while (hi - lo > kBucket) {
    const std::size_t mid = (lo + hi) / 2;
    offer(mid);
    const double along = x[axis_[mid]] - points_[mid][axis_[mid]];
    // The near side first, so the far side is usually pruned by the k-th distance found there.
    if (along <= 0.0) {
      nearest(lo, mid, x, k, heap);
      if (along * along > worst()) return;
      lo = mid + 1;
    } else {
      nearest(mid + 1, hi, x, k, heap);
      if (along * along > worst()) return;
      hi = mid;
    }
  }
  for (std::size_t i = lo; i < hi; ++i) offer(i);
}

}  // namespace isopoint
