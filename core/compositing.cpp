#include "core/compositing.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace isopoint {

Composite compositeSurfaces(const std::vector<SurfaceImage>& layers, const Camera& camera, const glm::vec3& background) {
  if (layers.empty()) throw std::invalid_argument("compositeSurfaces: no layers");
  const HitImage& first = *layers[0].hits;
  const std::size_t n = first.position.size();
  for (const SurfaceImage& l : layers)
    if (l.hits->position.size() != n || l.rgba->size() != 4 * n) throw std::invalid_argument("compositeSurfaces: layers differ in size");
  Composite out;
  out.rgba = *layers[0].rgba;
  out.front = HitImage::empty(first.width, first.height);
  std::vector<std::pair<double, std::size_t>> order;
  for (std::size_t i = 0; i < n; ++i) {
    order.clear();
    for (std::size_t l = 0; l < layers.size(); ++l)
      if (layers[l].hits->position[i].w > 0.5f) order.emplace_back(camera.depth(glm::dvec3(layers[l].hits->position[i])), l);
    if (order.empty()) continue;
    std::sort(order.begin(), order.end());
    out.front.position[i] = layers[order[0].second].hits->position[i];
    out.front.normal[i] = layers[order[0].second].hits->normal[i];
    double colour[3] = {0, 0, 0}, transmitted = 1.0;
    for (const auto& [depth, l] : order) {
      const double a = std::clamp(layers[l].opacity, 0.0, 1.0) * transmitted;
      for (int c = 0; c < 3; ++c) colour[c] += a * (*layers[l].rgba)[4 * i + c];
      transmitted -= a;
      if (transmitted <= 0) break;
    }
    for (int c = 0; c < 3; ++c) {
      const double v = colour[c] + std::max(transmitted, 0.0) * 255.0 * background[c];
      out.rgba[4 * i + c] = std::uint8_t(std::lround(std::clamp(v, 0.0, 255.0)));
    }
    out.rgba[4 * i + 3] = 255;
  }
  return out;
}

}  // namespace isopoint
