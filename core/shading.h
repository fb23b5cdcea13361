// Phong shading with a head light: the CPU twin of share/shaders/shade.frag, used for
// `--backend cpu` images.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "core/camera.h"
#include "core/ray_extract.h"

namespace isopoint {

inline constexpr glm::vec3 kBaseColour{0.93f, 0.88f, 0.78f};  ///< bone
inline constexpr glm::vec3 kBackground{0.07f, 0.08f, 0.10f};

/// Colour of a hit at p with unit normal n: ambient + diffuse + specular, light at the eye
/// (reflection of a head light equals the view direction, so specular is a power of N.L).
[[nodiscard]] inline glm::vec3 phongHeadLight(const glm::vec3& p, const glm::vec3& n, const glm::vec3& eye,
                                              const glm::vec3& forward, bool ortho, const glm::vec3& base) {
  glm::vec3 l = ortho ? -forward : glm::normalize(eye - p);
  float diffuse = std::abs(glm::dot(n, l));
  float specular = std::pow(diffuse, 48.0f);
  return glm::min(base * (0.12f + 0.78f * diffuse) + glm::vec3(0.22f * specular), glm::vec3(1.0f));
}

/// RGBA8 image (top row first) of a hit image; A = 255 where there is a hit.
[[nodiscard]] std::vector<std::uint8_t> shadeCpu(const HitImage& hits, const Camera& camera);

}  // namespace isopoint
