#include "gpu/ball_sprite.h"

#include <algorithm>

namespace isopoint::gpu {

bool ballDrawsAsPoint(const Camera& camera, const glm::dvec3& centre, double radius) {
  const double R = radius;
  const glm::dvec3 d = centre - camera.eye();
  const double z = glm::dot(d, camera.forward());
  const glm::dvec2 xy(glm::dot(d, camera.right()), glm::dot(d, camera.up()));
  const double aspect = double(camera.width()) / double(camera.height());
  glm::dvec2 a, b, halfExtent;
  if (camera.ortho()) {
    halfExtent = glm::dvec2(camera.orthoHalfHeight() * aspect, camera.orthoHalfHeight());
    a = xy - R, b = xy + R;
  } else {
    if (!(z - R > 1.01 * camera.nearPlane())) return false;
    halfExtent = glm::dvec2(camera.tanHalfFov() * aspect, camera.tanHalfFov());
    const double q = z * z - R * R;
    const glm::dvec2 root = R * glm::sqrt(glm::max(xy * xy + q, 0.0));
    a = (xy * z - root) / q, b = (xy * z + root) / q;
  }
  const glm::dvec2 size(camera.width(), camera.height());
  const glm::dvec2 lo = (0.5 * a / halfExtent + 0.5) * size, hi = (0.5 * b / halfExtent + 0.5) * size;
  return lo.x >= 1.0 && lo.y >= 1.0 && hi.x <= size.x - 1.0 && hi.y <= size.y - 1.0 &&
         std::max(hi.x - lo.x, hi.y - lo.y) <= kMaxPointSpritePixels;
}

}  // namespace isopoint::gpu
