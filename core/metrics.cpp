#include "core/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include <tbb/parallel_for.h>

namespace isopoint {

bool rayBox(const Ray& ray, const glm::dvec3& lo, const glm::dvec3& hi, double& t0, double& t1) {
  t0 = 0.0;
  t1 = INFINITY;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(ray.dir[a]) < 1e-15) {
      if (ray.origin[a] < lo[a] || ray.origin[a] > hi[a]) return false;
      continue;
    }
    double ta = (lo[a] - ray.origin[a]) / ray.dir[a], tb = (hi[a] - ray.origin[a]) / ray.dir[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 <= t1;
}

ImageError measureError(const HitImage& image, const Camera& camera, const Grid& grid, const Shape& truth) {
  Bounds box;
  box.add(grid.boxMin());
  box.add(grid.boxMax());
  return measureError(image, camera, box, grid.minSpacing(), truth);
}

ImageError measureError(const HitImage& image, const Camera& camera, const Bounds& box, double unit, const Shape& truth) {
  const std::size_t n = std::size_t(image.width) * image.height;
  std::vector<double> dist(n, -1.0), angle(n, 0.0), side(n, 0.0);
  std::vector<char> truthHit(n, 0);
  tbb::parallel_for(0, image.height, [&](int y) {
    for (int x = 0; x < image.width; ++x) {
      std::size_t id = std::size_t(y) * image.width + x;
      Ray ray = camera.ray(x, y);
      double t0, t1;
      if (rayBox(ray, box.lo, box.hi, t0, t1))
        truthHit[id] = firstSurfaceCrossing(truth, ray.origin, ray.dir, t0, t1, 0.25 * unit).has_value();
      if (image.position[id].w > 0.5f) {
        glm::dvec3 p(image.position[id]);
        dist[id] = truth.distance(p) / unit;
        side[id] = truth.signedField(p) < 0.0 ? -1.0 : 1.0;
        double c = std::abs(glm::dot(glm::dvec3(image.normal[id]), truth.normal(p)));
        angle[id] = std::acos(std::min(c, 1.0)) * 180.0 / 3.14159265358979323846;
      }
    }
  });
  ImageError e;
  std::vector<double> hits;
  double sumSq = 0, sumAngle = 0, sumSigned = 0;
  std::size_t covered = 0;
  for (std::size_t id = 0; id < n; ++id) {
    e.truthPixels += truthHit[id];
    if (dist[id] < 0) continue;
    hits.push_back(dist[id]);
    sumSq += dist[id] * dist[id];
    sumSigned += side[id] * dist[id];
    sumAngle += angle[id];
    e.maxVox = std::max(e.maxVox, dist[id]);
    if (truthHit[id]) ++covered;
    if (!truthHit[id] || dist[id] > 1.0) ++e.falseHits;
  }
  e.hitPixels = hits.size();
  if (!hits.empty()) {
    e.rmsVox = std::sqrt(sumSq / hits.size());
    e.biasVox = sumSigned / hits.size();
    e.normalMeanDeg = sumAngle / hits.size();
    std::size_t k = std::min(hits.size() - 1, std::size_t(std::ceil(0.95 * hits.size())) - 1);
    std::nth_element(hits.begin(), hits.begin() + k, hits.end());
    e.p95Vox = hits[k];
    e.falseHitRate = double(e.falseHits) / hits.size();
  }
  e.coverage = e.truthPixels ? double(covered) / e.truthPixels : 1.0;
  return e;
}

ReferenceError compareWithReference(const HitImage& image, const HitImage& reference, const Camera& camera, int windowPx) {
  if (image.width != reference.width || image.height != reference.height)
    throw std::invalid_argument("an image and its reference must have the same size");
  ReferenceError e;
  double sum = 0.0;
  std::size_t hits = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const bool inReference = reference.hit(x, y), inImage = image.hit(x, y);
      e.referencePixels += inReference;
      e.holes += inReference && !inImage;
      if (!inImage) continue;
      const glm::dvec3 p(image.position[std::size_t(y) * image.width + x]);
      double best = std::numeric_limits<double>::max();
      for (int dy = -windowPx; dy <= windowPx; ++dy)
        for (int dx = -windowPx; dx <= windowPx; ++dx) {
          const int rx = x + dx, ry = y + dy;
          if (rx < 0 || ry < 0 || rx >= image.width || ry >= image.height || !reference.hit(rx, ry)) continue;
          const glm::dvec3 q(reference.position[std::size_t(ry) * image.width + rx]);
          best = std::min(best, glm::length(p - q) / pixelScale(camera, q));
        }
      const double px = best == std::numeric_limits<double>::max() ? windowPx + 1.0 : best;
      if (inReference && px > windowPx) {
        const glm::dvec3 q(reference.position[std::size_t(y) * image.width + x]);
        if (camera.depth(p) > camera.depth(q)) {
          ++e.seeThrough;
          ++e.holes;
        }
      }
      sum += px;
      e.maxPx = std::max(e.maxPx, px);
      ++hits;
    }
  e.meanPx = hits ? sum / double(hits) : 0.0;
  e.coverage = e.referencePixels ? 1.0 - double(e.holes) / double(e.referencePixels) : 1.0;
  return e;
}

std::size_t countNonFinite(const HitImage& image) {
  std::size_t bad = 0;
  for (std::size_t i = 0; i < image.position.size(); ++i) {
    const glm::vec4 &p = image.position[i], &q = image.normal[i];
    bool ok = true;
    for (int a = 0; a < 4; ++a) ok = ok && std::isfinite(p[a]) && std::isfinite(q[a]);
    bad += !ok;
  }
  return bad;
}

}  // namespace isopoint
