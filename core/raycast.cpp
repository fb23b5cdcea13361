#include "core/raycast.h"

#include <cmath>

#include <tbb/parallel_for.h>

#include "core/metrics.h"

namespace isopoint {

glm::dvec3 trilinearGradientAt(const Grid& grid, GradientView gradient, const glm::dvec3& p) {
  glm::dvec3 idx = grid.toIndex(p), g;
  for (int a = 0; a < 3; ++a)
    g[a] = trilinearAt(grid.dims, idx, [&](int i, int j, int k) { return double(gradient.at(grid, i, j, k)[a]); });
  return g;
}

bool raycastFirstHit(const Grid& grid, GradientView gradient, const BrickOccupancy& occupancy, double iso,
                     const RaycastParams& params, const Ray& ray, glm::dvec3& hit, glm::dvec3& normal, double tMax,
                     RayApproach* closest) {
  RayApproach nearest;
  struct Report {
    RayApproach* to;
    const RayApproach& from;
    ~Report() {
      if (to) *to = from;
    }
  } report{closest, nearest};
  double t0, t1;
  if (!rayBox(ray, grid.boxMin(), grid.boxMax(), t0, t1)) return false;
  t1 = std::min(t1, tMax);
  if (!(t1 > t0)) return false;
  const double dt = params.step * grid.minSpacing();
  double tPrev = t0, sPrev = 0.0;
  bool sPrevKnown = true;  // after a skip the bracketing value is read only if it is needed
  double t = t0;
  for (int guard = 0; guard < 1 << 20; ++guard) {
    glm::dvec3 here = ray.origin + t * ray.dir;
    // A brick the iso-value does not cross holds no crossing (its values lie on one side of the
    // iso, and such bricks that touch share that side through their common voxels): the march
    // jumps past the cube of them around it onto the step grid, and the last grid point before the exit, still in the
    // cube, brackets any crossing just beyond it within one step. The samples and brackets are
    // those of the plain march: only grid points in bricks without a crossing are passed over.
    if (t < t1 && !occupancy.crossedBrickAt(here)) {
      const double exit = t + occupancy.emptyExitDistance(here, ray.dir);
      const double next = t0 + (std::floor((exit - t0) / dt) + 1.0) * dt;
      tPrev = std::max(t, next - dt);
      sPrevKnown = false;
      t = next;
      if (t > t1 && tPrev < t1) t = t1;
      else if (t > t1) return false;
      continue;
    }
    double s = grid.trilinear(here) - iso;
    if (std::abs(s) < nearest.absValue) nearest = RayApproach{t, std::abs(s)};
    if (!sPrevKnown) {
      sPrev = grid.trilinear(ray.origin + tPrev * ray.dir) - iso;
      sPrevKnown = true;
    }
    if (t > t0 && ((sPrev < 0) != (s < 0) || s == 0)) {
      double a = tPrev, b = t, sa = sPrev;
      for (int i = 0; i < params.bisections; ++i) {
        double m = 0.5 * (a + b);
        double sm = grid.trilinear(ray.origin + m * ray.dir) - iso;
        if ((sm < 0) == (sa < 0)) {
          a = m;
          sa = sm;
        } else {
          b = m;
        }
      }
      hit = ray.origin + 0.5 * (a + b) * ray.dir;
      glm::dvec3 g = trilinearGradientAt(grid, gradient, hit);
      double len = glm::length(g);
      normal = len > 0 ? g / len : -ray.dir;
      if (glm::dot(normal, ray.dir) > 0) normal = -normal;
      return true;
    }
    if (t >= t1) return false;
    tPrev = t;
    sPrev = s;
    t = std::min(t + dt, t1);
  }
  return false;
}

HitImage raycastCpu(const Grid& grid, GradientView gradient, const BrickOccupancy& occupancy, double iso,
                    const RaycastParams& params, const Camera& camera) {
  HitImage img = HitImage::empty(camera.width(), camera.height());
  tbb::parallel_for(0, img.height, [&](int y) {
    for (int x = 0; x < img.width; ++x) {
      glm::dvec3 hit, n;
      if (!raycastFirstHit(grid, gradient, occupancy, iso, params, camera.ray(x, y), hit, n)) continue;
      std::size_t id = std::size_t(y) * img.width + x;
      img.position[id] = glm::vec4(glm::vec3(hit), 1.0f);
      img.normal[id] = glm::vec4(glm::vec3(n), 0.0f);
    }
  });
  return img;
}

}  // namespace isopoint
