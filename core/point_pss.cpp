#include "core/point_pss.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <stdexcept>

#include <tbb/parallel_for.h>

#include "core/chebyshev_distance.h"
#include "core/kernel_cpp.h"
#include "core/shading.h"

namespace isopoint {
/// The sorted index stored in a ball entry's w.
int ballSlot(const glm::vec4& entry);
}  // namespace isopoint

namespace isopoint::kernel {
namespace {

// share/shaders/kernel/point_pss.glsl compiled as C++; its grid provider reads a PointGrid.
struct PointSurface {
  vec3 uPgOrigin;
  real uPgCell;
  ivec3 uPgDims;
  const PointGrid* grid;
  const std::vector<glm::vec4>* fits;

  vec3 gridPoint(int slot) const { return vec3(grid->points[std::size_t(slot)]); }
  int gridCellStart(int cell) const { return grid->cellStart[std::size_t(cell)]; }
  int ballCellStart(int cell) const { return grid->ballStart[std::size_t(cell)]; }
  int ballCellReach(int cell) const { return grid->ballReach[std::size_t(cell)]; }
  int ballEntry(int k, vec3& centre) const {
    const glm::vec4& e = grid->balls[std::size_t(k)];
    centre = vec3(e);
    return isopoint::ballSlot(e);
  }
  bool pointPolynomialAt(int slot, LocalPolynomial& p) const {
    const glm::vec4* f = &(*fits)[std::size_t(slot) * 3];
    p.n = vec3(f[1]);
    if (!(dot(p.n, p.n) > 0.0)) return false;
    p.q = vec3(f[0]);
    p.u = vec3(f[2]);
    p.w = cross(p.n, p.u);
    p.coeff = vec4(f[0].w, f[1].w, f[2].w, 0.0);
    return true;
  }

#include "share/shaders/kernel/point_pss.glsl"
};

}  // namespace
#include "core/kernel_dialect_end.h"
}  // namespace isopoint::kernel

namespace isopoint {

namespace {

kernel::PointSurface surfaceOf(const PointPssModel& m) {
  kernel::PointSurface k;
  k.uPgOrigin = m.grid.origin;
  k.uPgCell = m.grid.cell;
  k.uPgDims = m.grid.dims;
  k.uPointH = m.params.h;
  k.uPointBall = m.params.ballRadius;
  k.uPointIterations = m.params.iterations;
  k.grid = &m.grid;
  k.fits = &m.fits;
  return k;
}

}  // namespace

std::size_t PointGrid::bytes() const {
  return (points.size() + balls.size()) * sizeof(glm::vec4) + original.size() * sizeof(std::uint32_t) +
         (cellStart.size() + ballStart.size() + ballReach.size()) * sizeof(std::int32_t);
}

int ballSlot(const glm::vec4& entry) {
  std::int32_t slot;
  std::memcpy(&slot, &entry.w, sizeof slot);
  return slot;
}

PointPssParams pointPssParams(const PointCloud& cloud, double hSpacings, int iterations) {
  if (!(hSpacings > 0.0) || !std::isfinite(hSpacings)) throw std::invalid_argument("the smoothing length must be positive");
  const double spacing = meanPointSpacing(cloud);
  if (!(spacing > 0.0) || !std::isfinite(spacing))
    throw std::invalid_argument("the points have no spacing (fewer than two distinct points)");
  PointPssParams p;
  p.h = hSpacings * spacing;
  p.ballRadius = p.h;
  p.iterations = std::clamp(iterations, 1, 8);
  return p;
}

PointGrid buildPointGrid(const PointCloud& cloud, double cell, double ballRadius) {
  if (cloud.size() == 0) throw std::invalid_argument("the cloud is empty");
  if (!(cell > 0.0) || !(ballRadius > 0.0) || !std::isfinite(cell + ballRadius))
    throw std::invalid_argument("the grid's lengths must be positive");
  // Each point is listed in at most 27 ball cells (b <= cell): the indices must fit int32.
  if (cloud.size() > std::size_t(std::numeric_limits<std::int32_t>::max() / 32))
    throw std::invalid_argument("too many points for one grid (" + std::to_string(cloud.size()) + ")");
  const Bounds box = cloud.bounds();
  PointGrid g;
  g.origin = box.lo - glm::dvec3(ballRadius);
  const glm::dvec3 extent = box.hi - box.lo + glm::dvec3(2.0 * ballRadius);
  g.cell = std::max(cell, ballRadius);
  for (;;) {
    const glm::dvec3 d = glm::max(glm::ceil(extent / g.cell), glm::dvec3(1.0));
    if (d.x * d.y * d.z <= double(kMaxPointGridCells)) {
      g.dims = glm::ivec3(d);
      break;
    }
    g.cell *= 1.25;
  }
  const std::size_t cells = g.cellCount();
  const auto cellOf = [&](const glm::dvec3& p) {
    return glm::clamp(glm::ivec3(glm::floor((p - g.origin) / g.cell)), glm::ivec3(0), g.dims - 1);
  };
  const auto index = [&](const glm::ivec3& c) { return (std::size_t(c.z) * g.dims.y + c.y) * g.dims.x + c.x; };
  // Counting sort by cell.
  std::vector<std::uint32_t> cellOfPoint(cloud.size());
  g.cellStart.assign(cells + 1, 0);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    cellOfPoint[i] = std::uint32_t(index(cellOf(glm::dvec3(cloud.positions[i]))));
    ++g.cellStart[cellOfPoint[i] + 1];
  }
  for (std::size_t c = 0; c < cells; ++c) g.cellStart[c + 1] += g.cellStart[c];
  g.points.resize(cloud.size());
  g.original.resize(cloud.size());
  {
    std::vector<std::int32_t> next(g.cellStart.begin(), g.cellStart.end() - 1);
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const std::int32_t s = next[cellOfPoint[i]]++;
      g.points[std::size_t(s)] = glm::vec4(cloud.positions[i], 0.0f);
      g.original[std::size_t(s)] = std::uint32_t(i);
    }
  }
  // The ball lists: every cell the box of a point's ball overlaps.
  g.ballStart.assign(cells + 1, 0);
  const auto forBallCells = [&](std::size_t s, auto&& visit) {
    const glm::dvec3 p(g.points[s]);
    const glm::ivec3 lo = cellOf(p - ballRadius), hi = cellOf(p + ballRadius);
    for (int z = lo.z; z <= hi.z; ++z)
      for (int y = lo.y; y <= hi.y; ++y)
        for (int x = lo.x; x <= hi.x; ++x) visit(index({x, y, z}));
  };
  for (std::size_t s = 0; s < g.points.size(); ++s) forBallCells(s, [&](std::size_t c) { ++g.ballStart[c + 1]; });
  for (std::size_t c = 0; c < cells; ++c) g.ballStart[c + 1] += g.ballStart[c];
  g.balls.resize(std::size_t(g.ballStart[cells]));
  std::vector<std::int32_t> next(g.ballStart.begin(), g.ballStart.end() - 1);
  for (std::size_t s = 0; s < g.points.size(); ++s)
    forBallCells(s, [&](std::size_t c) {
      glm::vec4 e = g.points[s];
      const std::int32_t slot = std::int32_t(s);
      std::memcpy(&e.w, &slot, sizeof slot);
      g.balls[std::size_t(next[c]++)] = e;
    });
  // Each cell's distance to a listing one.
  std::vector<std::uint8_t> listing(cells);
  for (std::size_t c = 0; c < cells; ++c) listing[c] = g.ballStart[c + 1] > g.ballStart[c];
  g.ballReach = chebyshevDistances(g.dims, listing, PointGrid::kFarCells);
  return g;
}

PointPssModel buildPointPss(const PointCloud& cloud, const PointPssParams& params, const ProgressFn& progress) {
  PointPssModel m;
  m.params = params;
  m.grid = buildPointGrid(cloud, kernel::POINT_NEIGHBOUR_RADIUS * params.h, params.ballRadius);
  const std::size_t n = m.grid.points.size();
  m.fits.assign(3 * n, glm::vec4(0.0f));
  kernel::PointSurface k = surfaceOf(m);
  std::atomic<std::size_t> fitted{0}, done{0};
  std::mutex progressMutex;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 256), [&](const tbb::blocked_range<std::size_t>& range) {
    kernel::PointSurface local = k;
    std::size_t ok = 0;
    for (std::size_t s = range.begin(); s < range.end(); ++s) {
      const glm::dvec3 p(m.grid.points[s]);
      // A file's normal, where it has one, only starts the inverse power iteration.
      const glm::dvec3 guess = cloud.hasNormals() ? glm::dvec3(cloud.normals[m.grid.original[s]]) : glm::dvec3(0.0, 0.0, 1.0);
      kernel::LocalPolynomial poly;
      int budget = kernel::POINT_LOOP_BUDGET;
      if (local.pointLocalFit(p, guess, poly, budget) != kernel::FIT_OK) continue;
      if (!std::isfinite(poly.coeff.x + poly.coeff.y + poly.coeff.z + poly.coeff.w)) continue;
      const glm::dvec3 q = poly.q + poly.coeff.w * poly.n;  // the frame moved onto the quadric (D = 0)
      m.fits[3 * s] = glm::vec4(glm::vec3(q), float(poly.coeff.x));
      m.fits[3 * s + 1] = glm::vec4(glm::vec3(poly.n), float(poly.coeff.y));
      m.fits[3 * s + 2] = glm::vec4(glm::vec3(poly.u), float(poly.coeff.z));
      ++ok;
    }
    fitted += ok;
    const std::size_t d = done += range.size();
    if (progress) {
      std::lock_guard<std::mutex> lock(progressMutex);
      progress(double(d) / double(n));
    }
  });
  m.fitted = fitted;
  m.unfitted = n - m.fitted;
  return m;
}

int pointRayOutcome(const PointPssModel& model, const Ray& ray, glm::dvec3& hit, glm::dvec3& normal) {
  kernel::PointSurface k = surfaceOf(model);
  return k.pointSurfaceHit(ray.origin, ray.dir, hit, normal);
}

bool pointNearestPlaneHit(const PointPssModel& model, const Ray& ray, double& t, std::size_t& point) {
  kernel::PointSurface k = surfaceOf(model);
  int budget = kernel::POINT_LOOP_BUDGET, slot = -1;
  if (!k.pointNearestPlane(ray.origin, ray.dir, t, slot, budget) || slot < 0) return false;
  point = model.grid.original[std::size_t(slot)];
  return true;
}

bool pointInShadow(const PointPssModel& model, const glm::dvec3& hit, const glm::dvec3& n, const glm::dvec3& l) {
  kernel::PointSurface k = surfaceOf(model);
  return k.pointInShadow(hit, n, l);
}

bool pointMirrorHit(const PointPssModel& model, const glm::dvec3& hit, const glm::dvec3& n, const glm::dvec3& d,
                    glm::dvec3& reflected, glm::dvec3& reflectedNormal) {
  kernel::PointSurface k = surfaceOf(model);
  return k.pointMirrorHit(hit, n, d, reflected, reflectedNormal);
}

HitImage renderPointPssCpu(const PointPssModel& model, const Camera& camera, PointPssStats& stats, const ProgressFn& progress,
                           const glm::dvec3& shadowLight, bool reflect) {
  const bool shadows = glm::dot(shadowLight, shadowLight) > 0.0;
  HitImage img = HitImage::empty(camera.width(), camera.height());
  if (reflect) {
    img.reflectedPosition.assign(img.position.size(), glm::vec4(0.0f));
    img.reflectedNormal.assign(img.position.size(), glm::vec4(0.0f));
  }
  const kernel::PointSurface k = surfaceOf(model);
  std::mutex merge;
  std::atomic<int> rowsDone{0};
  tbb::parallel_for(tbb::blocked_range<int>(0, img.height), [&](const tbb::blocked_range<int>& rows) {
    kernel::PointSurface local = k;
    PointPssStats mine;
    for (int y = rows.begin(); y < rows.end(); ++y) {
      for (int x = 0; x < img.width; ++x) {
        const Ray ray = camera.ray(x, y);
        glm::dvec3 hit, n;
        const int outcome = local.pointSurfaceHit(ray.origin, ray.dir, hit, n);
        ++mine.outcomes[std::size_t(outcome)];
        if (outcome == kernel::POINT_MISSED || outcome == kernel::POINT_BUDGET) continue;
        const std::size_t i = std::size_t(y) * img.width + x;
        img.position[i] = glm::vec4(glm::vec3(hit), 1.0f);
        const bool dark = shadows && local.pointInShadow(hit, n, shadowLight);
        mine.shadowed += dark;
        img.normal[i] = glm::vec4(glm::vec3(n), dark ? kShadowFlag : 0.0f);
        glm::dvec3 q, nq;
        if (reflect && local.pointMirrorHit(hit, n, ray.dir, q, nq)) {
          ++mine.reflected;
          // The mirrored point's shadow: the same light test from where the mirror ray met it.
          const bool qDark = shadows && local.pointInShadow(q, nq, shadowLight);
          img.reflectedPosition[i] = glm::vec4(glm::vec3(q), 1.0f);
          img.reflectedNormal[i] = glm::vec4(glm::vec3(nq), qDark ? kShadowFlag : 0.0f);
        }
      }
    }
    std::lock_guard<std::mutex> lock(merge);
    for (std::size_t o = 0; o < mine.outcomes.size(); ++o) stats.outcomes[o] += mine.outcomes[o];
    stats.shadowed += mine.shadowed;
    stats.reflected += mine.reflected;
    rowsDone += rows.size();
    if (progress) progress(double(rowsDone) / double(img.height));
  });
  return img;
}

}  // namespace isopoint
