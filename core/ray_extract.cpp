#include "core/ray_extract.h"

#include "core/raycast.h"

#include <atomic>
#include <cmath>
#include <mutex>

#include <tbb/parallel_for.h>

namespace isopoint {

std::size_t HitImage::hitCount() const {
  std::size_t n = 0;
  for (const glm::vec4& p : position) n += p.w > 0.5f;
  return n;
}

void ExtractStats::add(const ExtractStats& o) {
  fragments += o.fragments;
  candidates += o.candidates;
  projected += o.projected;
  projections += o.projections;
  hits += o.hits;
  guardRejected += o.guardRejected;
  for (std::size_t i = 0; i < outcomes.size(); ++i) outcomes[i] += o.outcomes[i];
  for (std::size_t i = 0; i < events.size(); ++i) events[i] += o.events[i];
}

std::vector<std::pair<std::string, std::uint64_t>> ExtractStats::named() const {
  std::vector<std::pair<std::string, std::uint64_t>> out = {{"generated", fragments},  {"candidates", candidates},
                                                            {"projected", projected},  {"projections", projections},
                                                            {"hits", hits},            {"guard_rejected", guardRejected}};
  static const char* const outcomeNames[kernel::STATUS_COUNT] = {
      "", "zero_gradient", "no_weight", "left_ball", "no_intersection", "", "exhausted", "budget_exhausted"};
  for (int i = 0; i < kernel::STATUS_COUNT; ++i)
    if (*outcomeNames[i]) out.emplace_back(outcomeNames[i], outcomes[std::size_t(i)]);
  static const char* const eventNames[kernel::EVENT_COUNT] = {"polynomial_singular", "predictor_unsettled",
                                                              "corrector_unsettled", "brent_unconverged"};
  for (int i = 0; i < kernel::EVENT_COUNT; ++i) out.emplace_back(eventNames[i], events[std::size_t(i)]);
  return out;
}

HitImage HitImage::empty(int width, int height) {
  HitImage img;
  img.width = width;
  img.height = height;
  img.position.assign(std::size_t(width) * std::size_t(height), glm::vec4(0.0f));
  img.normal.assign(img.position.size(), glm::vec4(0.0f));
  return img;
}

HitImage extractCpu(const PssVolume& vol, const PssParams& params, const Camera& camera,
                    const BrickOccupancy& occupancy, const SlicePlan& plan, ExtractStats& stats,
                    const ProgressFn& progress) {
  HitImage img = HitImage::empty(camera.width(), camera.height());
  const PssConstants c = pssConstants(params, vol.grid);
  stats = ExtractStats{};
  const bool fallback = pssFallbackApplies(params, vol);
  std::mutex statsMutex;
  std::atomic<int> rowsDone{0};
  tbb::parallel_for(0, img.height, [&](int y) {
    ExtractStats row;
    for (int x = 0; x < img.width; ++x) {
      Ray ray = camera.ray(x, y);
      double along = glm::dot(ray.dir, plan.forward);
      if (!(along > 1e-9)) continue;
      double base = glm::dot(ray.origin - plan.eye, plan.forward);
      for (int k = 0; k < plan.count; ++k) {
        glm::dvec3 r = ray.origin + ((plan.depth(k) - base) / along) * ray.dir;
        if (!occupancy.occupiedAt(r)) continue;
        ++row.fragments;
        if (!isCandidate(vol, c, r)) continue;
        ++row.candidates;
        RayStep step = pssRayStep(vol, params, c, r, ray.dir);
        row.projected += step.projections > 0;
        row.projections += std::uint64_t(step.projections);
        ++row.outcomes[std::size_t(step.status)];
        for (int e = 0; e < kernel::EVENT_COUNT; ++e) row.events[std::size_t(e)] += (step.worst.events >> e) & 1;
        if (step.status == PssStatus::GuardRejected) ++row.guardRejected;
        if (step.status != PssStatus::Hit) continue;
        ++row.hits;
        std::size_t id = std::size_t(y) * img.width + x;
        img.position[id] = glm::vec4(glm::vec3(step.hit), 1.0f);
        img.normal[id] = glm::vec4(glm::vec3(step.normal), 0.0f);
        break;
      }
      if (!fallback) continue;
      const std::size_t id = std::size_t(y) * img.width + x;
      const bool hit = img.position[id].w > 0.5f;
      const double tEnd = hit ? glm::dot(glm::dvec3(img.position[id]) - ray.origin, ray.dir) - c.fallbackSlack : 1e300;
      glm::dvec3 p, n;
      if (raycastFirstHit(vol.grid, vol.gradient, occupancy, vol.surface.iso, RaycastParams{}, ray, p, n, tEnd)) {
        img.position[id] = glm::vec4(glm::vec3(p), 1.0f);
        img.normal[id] = glm::vec4(glm::vec3(n), 1.0f);
      }
    }
    {
      std::lock_guard<std::mutex> lock(statsMutex);
      stats.add(row);
    }
    int done = ++rowsDone;
    if (progress && (done % 16 == 0 || done == img.height)) progress(double(done) / img.height);
  });
  return img;
}

}  // namespace isopoint
