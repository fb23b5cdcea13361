#include "core/occupancy.h"

#include "core/chebyshev_distance.h"

#include <algorithm>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace isopoint {

namespace {

// The per-voxel quantity a brick's flag depends on, folded over a brick: the value range for an
// iso-surface, the largest squared gradient for a gradient surface. Folds keep std::min /
// std::max's treatment of NaN (never chosen) so the flags match a serial scan.
struct ColumnFold {
  bool gradient;
  std::vector<float> lo, hi;  // value min and max, or (hi only) the squared gradient's max

  void reset(int nx) {
    lo.assign(std::size_t(nx), INFINITY);
    hi.assign(std::size_t(nx), gradient ? 0.0f : -INFINITY);
  }
  void add(const Grid& grid, const std::vector<glm::vec3>& gradientField, int j, int k) {
    const std::size_t base = grid.index(0, j, k);
    const int nx = int(lo.size());
    if (gradient) {
      const glm::vec3* g = gradientField.data() + base;
      for (int i = 0; i < nx; ++i) {
        const float d = glm::dot(g[i], g[i]);
        hi[i] = d > hi[i] ? d : hi[i];
      }
      return;
    }
    const float* v = grid.values.data() + base;
    for (int i = 0; i < nx; ++i) {
      lo[i] = v[i] < lo[i] ? v[i] : lo[i];
      hi[i] = v[i] > hi[i] ? v[i] : hi[i];
    }
  }
};

}  // namespace

BrickOccupancy::BrickOccupancy(const Grid& grid, const std::vector<glm::vec3>& gradient, const SurfaceSpec& surface,
                               double maxGradient, int brickSize)
    : dims_(grid.dims), size_(brickSize), origin_(grid.origin), spacing_(grid.spacing) {
  glm::ivec3 cells = glm::max(dims_ - 1, glm::ivec3(1));
  bricks_ = (cells + size_ - 1) / size_;
  flags_.assign(std::size_t(bricks_.x) * bricks_.y * bricks_.z, 0);
  crossing_.assign(flags_.size(), 0);
  const double inv = maxGradient > 0 ? 1.0 / (maxGradient * maxGradient) : 0.0;
  const bool byGradient = surface.kind == SurfaceKind::Gradient;
  // A brick covers voxels lo..hi inclusive, so neighbours share a face of voxels. One row of
  // bricks (fixed by, bz) folds its voxel rows column-wise first, over the whole x extent at once,
  // then each brick folds its few columns.
  tbb::parallel_for(tbb::blocked_range<int>(0, bricks_.y * bricks_.z), [&](const tbb::blocked_range<int>& r) {
    ColumnFold fold{byGradient, {}, {}};
    for (int row = r.begin(); row < r.end(); ++row) {
      const int by = row % bricks_.y, bz = row / bricks_.y;
      const glm::ivec3 lo = glm::ivec3(0, by, bz) * size_;
      const glm::ivec3 hi = glm::min(lo + size_, dims_ - 1);
      fold.reset(dims_.x);
      for (int k = lo.z; k <= hi.z; ++k)
        for (int j = lo.y; j <= hi.y; ++j) fold.add(grid, gradient, j, k);
      for (int bx = 0; bx < bricks_.x; ++bx) {
        const int i0 = bx * size_, i1 = std::min(i0 + size_, dims_.x - 1);
        float vmin = INFINITY, vmax = byGradient ? 0.0f : -INFINITY;
        for (int i = i0; i <= i1; ++i) {
          vmin = fold.lo[i] < vmin ? fold.lo[i] : vmin;
          vmax = fold.hi[i] > vmax ? fold.hi[i] : vmax;
        }
        // inv * max(d) = max(inv * d) for inv >= 0; inv = 0 gives the scan's 0 even when d is inf.
        const bool on = byGradient ? (inv > 0 ? double(vmax) * inv : 0.0) >= surface.threshold
                                   : (vmin <= surface.iso + surface.threshold && vmax >= surface.iso - surface.threshold);
        const std::size_t b = (std::size_t(bz) * bricks_.y + by) * bricks_.x + bx;
        flags_[b] = on;
        crossing_[b] = byGradient ? on : (vmin <= surface.iso && vmax >= surface.iso);
      }
    }
  });
  buildEmptyDistances();
}

bool BrickOccupancy::occupied(int bx, int by, int bz) const {
  return flags_[(std::size_t(bz) * bricks_.y + by) * bricks_.x + bx] != 0;
}

bool BrickOccupancy::occupiedAt(const glm::dvec3& p) const {
  glm::dvec3 idx = (p - origin_) / spacing_;
  for (int a = 0; a < 3; ++a)
    if (idx[a] < 0 || idx[a] > std::max(dims_[a] - 1, 0)) return false;
  glm::ivec3 b = glm::min(glm::ivec3(glm::floor(idx / double(size_))), bricks_ - 1);
  return occupied(b.x, b.y, b.z);
}

void BrickOccupancy::buildEmptyDistances() {
  const std::vector<std::int32_t> d = chebyshevDistances(bricks_, crossing_, kFarEmpty);
  emptyDistance_.assign(d.begin(), d.end());  // each below kFarEmpty, or kFarEmpty itself
}

bool BrickOccupancy::crossedBrickAt(const glm::dvec3& p) const {
  const glm::dvec3 idx = (p - origin_) / spacing_;
  const glm::ivec3 b = glm::clamp(glm::ivec3(glm::floor(idx / double(size_))), glm::ivec3(0), bricks_ - 1);
  return crossing_[(std::size_t(b.z) * bricks_.y + b.y) * bricks_.x + b.x] != 0;
}

double BrickOccupancy::emptyExitDistance(const glm::dvec3& p, const glm::dvec3& dir, int* reachOut) const {
  glm::dvec3 idx = (p - origin_) / spacing_;
  const glm::ivec3 b = glm::clamp(glm::ivec3(glm::floor(idx / double(size_))), glm::ivec3(0), bricks_ - 1);
  const int r = emptyDistance_[(std::size_t(b.z) * bricks_.y + b.y) * bricks_.x + b.x];
  if (reachOut) *reachOut = r;
  // Every brick within Chebyshev distance r - 1 of b is empty: the bricks [c0, c1) cover voxels
  // c0 s .. min(c1 s, dims - 1), as brickBox does for one.
  const glm::ivec3 c0 = glm::max(b - (r - 1), glm::ivec3(0)), c1 = glm::min(b + r, bricks_);
  const glm::ivec3 l = c0 * size_, h = glm::max(glm::min(c1 * size_, dims_ - 1), l);
  const glm::dvec3 lo = origin_ + glm::dvec3(l) * spacing_, hi = origin_ + glm::dvec3(h) * spacing_;
  double t = INFINITY;
  for (int a = 0; a < 3; ++a) {
    if (dir[a] > 1e-12) t = std::min(t, (hi[a] - p[a]) / dir[a]);
    else if (dir[a] < -1e-12) t = std::min(t, (lo[a] - p[a]) / dir[a]);
  }
  return std::max(t, 0.0);
}

std::size_t BrickOccupancy::occupiedCount() const {
  return std::size_t(std::count(flags_.begin(), flags_.end(), std::uint8_t(1)));
}

void BrickOccupancy::brickBox(int bx, int by, int bz, glm::dvec3& lo, glm::dvec3& hi) const {
  glm::ivec3 l = glm::ivec3(bx, by, bz) * size_;
  glm::ivec3 h = glm::max(glm::min(l + size_, dims_ - 1), l);
  lo = origin_ + glm::dvec3(l) * spacing_;
  hi = origin_ + glm::dvec3(h) * spacing_;
}

SlicePlan makeSlicePlan(const Camera& camera, const Grid& grid, double b) {
  SlicePlan plan;
  plan.eye = camera.eye();
  plan.forward = camera.forward();
  plan.spacing = b;
  glm::dvec3 lo = grid.boxMin(), hi = grid.boxMax();
  double dmin = INFINITY, dmax = -INFINITY;
  for (int c = 0; c < 8; ++c) {
    glm::dvec3 p(c & 1 ? hi.x : lo.x, c & 2 ? hi.y : lo.y, c & 4 ? hi.z : lo.z);
    double d = camera.depth(p);
    dmin = std::min(dmin, d);
    dmax = std::max(dmax, d);
  }
  dmin = std::max(dmin, camera.nearPlane());
  plan.first = dmin + 0.5 * b;
  plan.count = dmax > plan.first ? int(std::floor((dmax - plan.first) / b)) + 1 : 0;
  return plan;
}

namespace {

// Polygon where the plane dot(p - eye, f) = d cuts the box, as a triangle fan appended to out.
void clipPlaneToBox(const SlicePlan& plan, double d, const glm::dvec3& lo, const glm::dvec3& hi,
                    std::vector<glm::vec3>& out) {
  static const int edges[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3},
                                   {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
  glm::dvec3 corner[8];
  double s[8];
  for (int c = 0; c < 8; ++c) {
    corner[c] = glm::dvec3(c & 1 ? hi.x : lo.x, c & 2 ? hi.y : lo.y, c & 4 ? hi.z : lo.z);
    s[c] = glm::dot(corner[c] - plan.eye, plan.forward) - d;
  }
  glm::dvec3 pts[12];
  int n = 0;
  for (const auto& e : edges) {
    double a = s[e[0]], b = s[e[1]];
    if ((a < 0) == (b < 0)) continue;
    double t = a / (a - b);
    pts[n++] = corner[e[0]] + t * (corner[e[1]] - corner[e[0]]);
  }
  if (n < 3) return;
  glm::dvec3 centre(0.0);
  for (int i = 0; i < n; ++i) centre += pts[i];
  centre /= n;
  glm::dvec3 u = glm::normalize(glm::abs(plan.forward.x) < 0.9 ? glm::cross(plan.forward, glm::dvec3(1, 0, 0))
                                                               : glm::cross(plan.forward, glm::dvec3(0, 1, 0)));
  glm::dvec3 v = glm::cross(plan.forward, u);
  double angle[12];
  int order[12];
  for (int i = 0; i < n; ++i) {
    angle[i] = std::atan2(glm::dot(pts[i] - centre, v), glm::dot(pts[i] - centre, u));
    order[i] = i;
  }
  std::sort(order, order + n, [&](int a, int b) { return angle[a] < angle[b]; });
  for (int i = 1; i + 1 < n; ++i) {
    out.emplace_back(pts[order[0]]);
    out.emplace_back(pts[order[i]]);
    out.emplace_back(pts[order[i + 1]]);
  }
}

}  // namespace

std::vector<glm::vec3> sliceTriangles(const SlicePlan& plan, const BrickOccupancy& occupancy) {
  struct Span {
    glm::dvec3 lo, hi;
    int first, last;
  };
  std::vector<Span> spans;
  glm::ivec3 nb = occupancy.brickDims();
  for (int bz = 0; bz < nb.z; ++bz)
    for (int by = 0; by < nb.y; ++by)
      for (int bx = 0; bx < nb.x; ++bx) {
        if (!occupancy.occupied(bx, by, bz)) continue;
        Span sp;
        occupancy.brickBox(bx, by, bz, sp.lo, sp.hi);
        double dmin = INFINITY, dmax = -INFINITY;
        for (int c = 0; c < 8; ++c) {
          glm::dvec3 p(c & 1 ? sp.hi.x : sp.lo.x, c & 2 ? sp.hi.y : sp.lo.y, c & 4 ? sp.hi.z : sp.lo.z);
          double d = glm::dot(p - plan.eye, plan.forward);
          dmin = std::min(dmin, d);
          dmax = std::max(dmax, d);
        }
        sp.first = std::max(0, int(std::ceil((dmin - plan.first) / plan.spacing)));
        sp.last = std::min(plan.count - 1, int(std::floor((dmax - plan.first) / plan.spacing)));
        if (sp.first <= sp.last) spans.push_back(sp);
      }
  // Bucket spans by slice so the output runs front to back.
  std::vector<std::vector<int>> bySlice(std::max(plan.count, 0));
  for (int i = 0; i < int(spans.size()); ++i)
    for (int k = spans[i].first; k <= spans[i].last; ++k) bySlice[k].push_back(i);
  std::vector<glm::vec3> out;
  for (int k = 0; k < plan.count; ++k)
    for (int i : bySlice[k]) clipPlaneToBox(plan, plan.depth(k), spans[i].lo, spans[i].hi, out);
  return out;
}

}  // namespace isopoint
