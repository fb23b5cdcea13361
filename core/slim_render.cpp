#include "core/slim_render.h"

#include <cmath>

#include <mutex>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace isopoint {

HitImage renderSlimCpu(const SlimModel& model, const SlimIndex& index, const Camera& camera, SlimFrameStats& stats,
                       const ProgressFn& progress) {
  HitImage img = HitImage::empty(camera.width(), camera.height());
  std::mutex merge;
  tbb::parallel_for(tbb::blocked_range<int>(0, img.height), [&](const tbb::blocked_range<int>& rows) {
    SlimFrameStats local;
    for (int y = rows.begin(); y < rows.end(); ++y) {
      for (int x = 0; x < img.width; ++x) {
        const Ray ray = camera.ray(x, y);
        glm::dvec3 hit, n;
        SlimHitInfo info;
        if (!slimRayHit(model, index, ray, hit, n, &info)) continue;
        if (glm::dot(n, ray.dir) > 0) n = -n;
        const std::size_t i = std::size_t(y) * img.width + x;
        img.position[i] = glm::vec4(glm::vec3(hit), 1.0f);
        img.normal[i] = glm::vec4(glm::vec3(n), 0.0f);
        ++local.hits;
        local.meanCurvatureSum += info.meanCurvature;
        local.gaussianCurvatureSum += info.gaussianCurvature;
      }
    }
    std::lock_guard<std::mutex> lock(merge);
    stats.hits += local.hits;
    stats.meanCurvatureSum += local.meanCurvatureSum;
    stats.gaussianCurvatureSum += local.gaussianCurvatureSum;
  });
  if (progress) progress(1.0);
  return img;
}

std::vector<SlimPrincipal> slimPixelPrincipal(const SlimModel& model, const SlimIndex& index, const Camera& camera,
                                              const HitImage& hits) {
  std::vector<SlimPrincipal> out(hits.position.size());
  tbb::parallel_for(tbb::blocked_range<int>(0, hits.height), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y < rows.end(); ++y)
      for (int x = 0; x < hits.width; ++x) {
        const std::size_t i = std::size_t(y) * hits.width + x;
        if (hits.position[i].w < 0.5f) continue;
        glm::dvec3 hit, n;
        SlimHitInfo info;
        if (!slimRayHit(model, index, camera.ray(x, y), hit, n, &info)) continue;
        out[i] = {info.maxCurvature, info.minCurvature, info.maxDirection};
      }
  });
  return out;
}

std::vector<double> slimPixelCurvature(const SlimModel& model, const SlimIndex& index, const Camera& camera, const HitImage& hits,
                                       SlimCurvature which) {
  const std::vector<SlimPrincipal> k = slimPixelPrincipal(model, index, camera, hits);
  std::vector<double> out(k.size());
  for (std::size_t i = 0; i < k.size(); ++i)
    out[i] = which == SlimCurvature::Mean       ? 0.5 * (k[i].kMax + k[i].kMin)
             : which == SlimCurvature::Gaussian ? k[i].kMax * k[i].kMin
                                                : k[i].kMax;
  return out;
}

}  // namespace isopoint
