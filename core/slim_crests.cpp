#include "core/slim_crests.h"

#include <algorithm>
#include <cmath>

namespace isopoint {

namespace {

// The screen image (x right, y down, pixels up to a common scale) of a small step from p along d.
glm::dvec2 screenDirection(const Camera& camera, const glm::dvec3& p, const glm::dvec3& d) {
  auto screen = [&](const glm::dvec3& q) {
    const glm::dvec3 r = q - camera.eye();
    const double z = camera.ortho() ? 1.0 : glm::dot(r, camera.forward());
    return glm::dvec2(glm::dot(r, camera.right()), -glm::dot(r, camera.up())) / z;
  };
  const double step = 1e-3 * std::max(1.0, glm::length(p - camera.eye()));
  return screen(p + step * d) - screen(p);
}

}  // namespace

double slimCrestThreshold(const std::vector<SlimPrincipal>& k, double boundingRadius) {
  const double floor = boundingRadius > 0.0 ? 2.0 / boundingRadius : 0.0;
  std::vector<double> magnitudes;
  for (const SlimPrincipal& p : k)
    if (std::isfinite(p.kMax) && std::isfinite(p.kMin)) magnitudes.push_back(std::max(std::abs(p.kMax), std::abs(p.kMin)));
  if (magnitudes.empty()) return floor;
  std::nth_element(magnitudes.begin(), magnitudes.begin() + std::ptrdiff_t(magnitudes.size() / 2), magnitudes.end());
  return std::max(floor, 4.0 * magnitudes[magnitudes.size() / 2]);
}

SlimCrests slimCrestLines(const HitImage& hits, const Camera& camera, const std::vector<SlimPrincipal>& k, double threshold,
                          double boundingRadius) {
  SlimCrests out;
  out.threshold = threshold > 0.0 ? threshold : slimCrestThreshold(k, boundingRadius);
  out.pixels.assign(k.size(), Crest::None);
  if (!(out.threshold > 0.0)) return out;
  const int w = hits.width, h = hits.height;
  auto valid = [&](int x, int y) {
    return x >= 0 && y >= 0 && x < w && y < h && std::isfinite(k[std::size_t(y) * w + x].kMax);
  };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t i = std::size_t(y) * w + x;
      const SlimPrincipal& c = k[i];
      if (!valid(x, y)) continue;
      const bool ridge = c.kMax > 0.0 && c.kMax >= std::abs(c.kMin) && c.kMax >= out.threshold;
      const bool ravine = !ridge && c.kMin < 0.0 && -c.kMin >= std::abs(c.kMax) && -c.kMin >= out.threshold;
      if (!ridge && !ravine) continue;
      // The curvature's own direction: kmax's for a ridge, the other principal direction for a ravine.
      const glm::dvec3 p(hits.position[i]), n(hits.normal[i]);
      const glm::dvec3 d = ridge ? c.maxDirection : glm::cross(glm::dvec3(n), c.maxDirection);
      const glm::dvec2 s = screenDirection(camera, p, d);
      const double m = std::max(std::abs(s.x), std::abs(s.y));
      if (!(m > 0.0)) continue;
      // The 8-neighbour nearest that direction, and its opposite.
      const int dx = int(std::lround(s.x / m)), dy = int(std::lround(s.y / m));
      if (!valid(x + dx, y + dy) || !valid(x - dx, y - dy)) continue;
      const SlimPrincipal &a = k[std::size_t(y + dy) * w + x + dx], &b = k[std::size_t(y - dy) * w + x - dx];
      const bool extremum = ridge ? c.kMax >= a.kMax && c.kMax >= b.kMax && (c.kMax > a.kMax || c.kMax > b.kMax)
                                  : c.kMin <= a.kMin && c.kMin <= b.kMin && (c.kMin < a.kMin || c.kMin < b.kMin);
      if (!extremum) continue;
      out.pixels[i] = ridge ? Crest::Ridge : Crest::Ravine;
      ++(ridge ? out.ridges : out.ravines);
    }
  return out;
}

}  // namespace isopoint
