#include "core/shading.h"

namespace isopoint {

std::vector<std::uint8_t> shadeCpu(const HitImage& hits, const Camera& camera) {
  std::vector<std::uint8_t> rgba(hits.position.size() * 4);
  for (std::size_t i = 0; i < hits.position.size(); ++i) {
    bool hit = hits.position[i].w > 0.5f;
    glm::vec3 c = hit ? phongHeadLight(glm::vec3(hits.position[i]), glm::vec3(hits.normal[i]), glm::vec3(camera.eye()),
                                       glm::vec3(camera.forward()), camera.ortho(), kBaseColour)
                      : kBackground;
    for (int a = 0; a < 3; ++a) rgba[4 * i + a] = std::uint8_t(std::lround(glm::clamp(c[a], 0.0f, 1.0f) * 255.0f));
    rgba[4 * i + 3] = hit ? 255 : 0;
  }
  return rgba;
}

}  // namespace isopoint
