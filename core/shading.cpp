#include "core/shading.h"

namespace isopoint {

glm::vec3 lightDirection(const ShadingOptions& o, const Camera& camera) {
  if (o.lightAzimuthDeg == 0 && o.lightElevationDeg == 0) return glm::vec3(0.0f);
  const double deg = 3.14159265358979323846 / 180.0;
  double az = o.lightAzimuthDeg * deg, el = o.lightElevationDeg * deg;
  glm::dvec3 l = std::cos(el) * (std::cos(az) * -camera.forward() + std::sin(az) * camera.right()) + std::sin(el) * camera.up();
  return glm::vec3(glm::normalize(l));
}

float screenCurvature(const HitImage& hits, int x, int y) {
  // Along each image axis: H_axis = (n+ - n-) . (p+ - p-) / |p+ - p-|^2, the derivative of the
  // normal along the surface in that direction; H = their mean over the axes with two hits.
  auto at = [&](int i, int j) { return std::size_t(j) * hits.width + i; };
  float sum = 0;
  int axes = 0;
  for (int axis = 0; axis < 2; ++axis) {
    int x0 = axis == 0 ? x - 1 : x, x1 = axis == 0 ? x + 1 : x, y0 = axis == 1 ? y - 1 : y, y1 = axis == 1 ? y + 1 : y;
    if (x0 < 0 || y0 < 0 || x1 >= hits.width || y1 >= hits.height) continue;
    if (!hits.hit(x0, y0) || !hits.hit(x1, y1)) continue;
    glm::vec3 dp = glm::vec3(hits.position[at(x1, y1)]) - glm::vec3(hits.position[at(x0, y0)]);
    glm::vec3 dn = glm::vec3(hits.normal[at(x1, y1)]) - glm::vec3(hits.normal[at(x0, y0)]);
    float len2 = glm::dot(dp, dp);
    if (!(len2 > 0)) continue;
    sum += glm::dot(dn, dp) / len2;
    ++axes;
  }
  return axes ? sum / float(axes) : 0.0f;
}

std::vector<std::uint8_t> shadeCpu(const HitImage& hits, const Camera& camera, const ShadingOptions& options,
                                   const std::vector<glm::vec3>* bases) {
  std::vector<std::uint8_t> rgba(hits.position.size() * 4);
  const glm::vec3 l = lightDirection(options, camera);
  for (std::size_t i = 0; i < hits.position.size(); ++i) {
    bool hit = hits.position[i].w > 0.5f;
    glm::vec3 base = bases ? (*bases)[i] : options.baseColour;
    if (hit && options.colourMap == ColourMap::Curvature) {
      int x = int(i % std::size_t(hits.width)), y = int(i / std::size_t(hits.width));
      base = curvatureTint(base, screenCurvature(hits, x, y) * float(options.curvatureScale));
    }
    if (hit && options.colourMap == ColourMap::Method) base = methodTint(base, hits.normal[i].w);
    glm::vec3 p(hits.position[i]), n(hits.normal[i]), eye(camera.eye()), fwd(camera.forward());
    glm::vec3 c = !hit ? kBackground
                  : hits.normal[i].w < -0.5f ? kAmbient * base  // in shadow
                  : l == glm::vec3(0.0f)     ? phongHeadLight(p, n, eye, fwd, camera.ortho(), base)
                                             : phongDirectional(p, n, l, eye, fwd, camera.ortho(), base);
    if (hit && hits.hasReflection() && options.reflectivity > 0.0) {
      const glm::vec4& q = hits.reflectedPosition[i];
      const glm::vec3 mirror = q.w > 0.5f ? mirrorColour(p, glm::vec3(q), glm::vec3(hits.reflectedNormal[i]), hits.reflectedNormal[i].w,
                                                         l, eye, fwd, camera.ortho(), options.baseColour)
                                          : kBackground;
      c = glm::mix(c, mirror, float(options.reflectivity));
    }
    for (int a = 0; a < 3; ++a) rgba[4 * i + a] = std::uint8_t(std::lround(glm::clamp(c[a], 0.0f, 1.0f) * 255.0f));
    rgba[4 * i + 3] = hit ? 255 : 0;
  }
  return rgba;
}

}  // namespace isopoint
