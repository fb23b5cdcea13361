#include "core/ray_extract.h"

#include <atomic>
#include <cmath>

#include <tbb/parallel_for.h>

namespace isopoint {

std::size_t HitImage::hitCount() const {
  std::size_t n = 0;
  for (const glm::vec4& p : position) n += p.w > 0.5f;
  return n;
}

bool isCandidate(const PssVolume& vol, const PssConstants& c, const glm::dvec3& r) {
  glm::dvec3 idx = vol.grid.toIndex(r);
  glm::dvec3 grad;
  for (int a = 0; a < 3; ++a)
    grad[a] = trilinearAt(vol.grid.dims, idx, [&](int i, int j, int k) { return double(vol.gradient[vol.grid.index(i, j, k)][a]); });
  if (vol.surface.kind == SurfaceKind::Gradient) return featurePasses(featureAt(vol.surface, 0.0, grad, vol.maxGradient), vol.surface);
  double dv = std::abs(vol.surface.iso - vol.grid.trilinear(r));
  if (!(dv <= vol.surface.threshold)) return false;
  // Distance band (not in paper 001): the first-order distance to the iso-surface must lie within
  // c.band; in flat regions whose values sit within tau of the iso this skips the projection.
  return !(c.band > 0) || dv <= c.band * glm::length(grad);
}

HitImage extractCpu(const PssVolume& vol, const PssParams& params, const Camera& camera,
                    const BrickOccupancy& occupancy, const SlicePlan& plan, ExtractStats& stats,
                    const ProgressFn& progress) {
  HitImage img;
  img.width = camera.width();
  img.height = camera.height();
  img.position.assign(std::size_t(img.width) * img.height, glm::vec4(0.0f));
  img.normal.assign(img.position.size(), glm::vec4(0.0f));
  const PssConstants c = pssConstants(params, vol.grid);
  std::atomic<std::uint64_t> fragments{0}, candidates{0}, projected{0}, projections{0}, hits{0}, guard{0};
  std::atomic<int> rowsDone{0};
  tbb::parallel_for(0, img.height, [&](int y) {
    std::uint64_t f = 0, cand = 0, proj = 0, projs = 0, h = 0, g = 0;
    for (int x = 0; x < img.width; ++x) {
      Ray ray = camera.ray(x, y);
      double along = glm::dot(ray.dir, plan.forward);
      if (!(along > 1e-9)) continue;
      double base = glm::dot(ray.origin - plan.eye, plan.forward);
      for (int k = 0; k < plan.count; ++k) {
        glm::dvec3 r = ray.origin + ((plan.depth(k) - base) / along) * ray.dir;
        if (!occupancy.occupiedAt(r)) continue;
        ++f;
        if (!isCandidate(vol, c, r)) continue;
        ++cand;
        RayStep step = pssRayStep(vol, params, c, r, ray.dir);
        proj += step.projections > 0;
        projs += std::uint64_t(step.projections);
        if (step.status == PssStatus::GuardRejected) ++g;
        if (step.status != PssStatus::Hit) continue;
        ++h;
        std::size_t id = std::size_t(y) * img.width + x;
        img.position[id] = glm::vec4(glm::vec3(step.hit), 1.0f);
        img.normal[id] = glm::vec4(glm::vec3(step.normal), 0.0f);
        break;
      }
    }
    fragments += f;
    candidates += cand;
    projected += proj;
    projections += projs;
    hits += h;
    guard += g;
    int done = ++rowsDone;
    if (progress && (done % 16 == 0 || done == img.height)) progress(double(done) / img.height);
  });
  stats.fragments = fragments;
  stats.candidates = candidates;
  stats.projected = projected;
  stats.projections = projections;
  stats.hits = hits;
  stats.guardRejected = guard;
  return img;
}

}  // namespace isopoint
