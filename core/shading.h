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

/// How hits are coloured: bone with a light, tinted by the surface's mean curvature, or by the
/// method that made the hit (the PSS's own hits in bone, its fallback's in kFallbackColour).
/// Value and Labels shade every hit in its own base colour (core/value_colouring.h), passed to
/// shadeCpu per pixel.
/// MeanCurvature, GaussianCurvature, MaxCurvature: SLIM's blended H, K, k_max per pixel (app/, on the CPU).
enum class ColourMap { None, Curvature, Method, Value, Labels, MeanCurvature, GaussianCurvature, MaxCurvature };

/// The tint of fallback hits under ColourMap::Method (the GLSL twin shade.frag uses the same).
inline constexpr glm::vec3 kFallbackColour{0.95f, 0.55f, 0.10f};
/// A hit's normal.w when it lies in shadow (the point PSS's --shadows): lit by the ambient term only.
inline constexpr float kShadowFlag = -1.0f;
/// The ambient share of the base colour (Phong's constant term here and in shade.frag).
inline constexpr float kAmbient = 0.12f;

/// Shading choices shared by `render` (--light, --colour) and the viewer's panel.
struct ShadingOptions {
  /// Light direction relative to the view: 0,0 is the head light (a point light at the eye);
  /// otherwise a directional light turned by the azimuth about the view's up and the elevation
  /// towards it.
  double lightAzimuthDeg = 0, lightElevationDeg = 0;
  ColourMap colourMap = ColourMap::None;
  /// The surface's colour (a --surface's colour=; bone by default).
  glm::vec3 baseColour = kBaseColour;
  /// Curvature that saturates the map: |H| * curvatureScale = 1 (mm; the caller sets 4 voxels).
  double curvatureScale = 4.0;
  /// The share of a hit's colour its mirror reflection takes, where the method traced one (the
  /// point PSS's --reflect; a mirror ray that leaves the surface reflects the background); 0: none.
  double reflectivity = 0.0;
};

/// --reflect's share when --reflectivity does not say.
inline constexpr double kDefaultReflectivity = 0.35;

/// Unit vector towards a directional light, or zero for the head light.
[[nodiscard]] glm::vec3 lightDirection(const ShadingOptions& options, const Camera& camera);

/// Phong with a directional light l (unit, towards the light), reflection about n.
[[nodiscard]] inline glm::vec3 phongDirectional(const glm::vec3& p, const glm::vec3& n, const glm::vec3& l,
                                                const glm::vec3& eye, const glm::vec3& forward, bool ortho,
                                                const glm::vec3& base) {
  glm::vec3 v = ortho ? -forward : glm::normalize(eye - p);
  glm::vec3 nf = glm::dot(n, v) < 0 ? -n : n;  // the side facing the viewer
  float diffuse = std::max(glm::dot(nf, l), 0.0f);
  glm::vec3 r = 2.0f * glm::dot(nf, l) * nf - l;
  float specular = diffuse > 0 ? std::pow(std::max(glm::dot(r, v), 0.0f), 48.0f) : 0.0f;
  return glm::min(base * (0.12f + 0.78f * diffuse) + glm::vec3(0.22f * specular), glm::vec3(1.0f));
}

/// The colour a mirror ray brings back: its hit q (normal nq) lit as the frame is, by the
/// directional light l or (l = 0) the head light at the eye, and seen from the point p the mirror
/// ray left; a q in shadow (nqFlag = kShadowFlag) gets the ambient term only.
[[nodiscard]] inline glm::vec3 mirrorColour(const glm::vec3& p, const glm::vec3& q, const glm::vec3& nq, float nqFlag,
                                            const glm::vec3& l, const glm::vec3& eye, const glm::vec3& forward, bool ortho,
                                            const glm::vec3& base) {
  if (nqFlag < -0.5f) return kAmbient * base;
  const glm::vec3 light = l != glm::vec3(0.0f) ? l : ortho ? -forward : glm::normalize(eye - q);
  return phongDirectional(q, nq, light, p, forward, false, base);
}

/// Mean curvature (1/mm, positive where the surface bulges towards the viewer) at pixel (x, y),
/// from central differences of the normal against the position across neighbouring hits; 0 where
/// no neighbour hits. Screen-space, so it is an estimate at the pixel's footprint.
[[nodiscard]] float screenCurvature(const HitImage& hits, int x, int y);

/// The base colour of a hit under a colour map that depends on the hit alone (Method): the
/// fallback's hits carry 1 in the normal's w.
[[nodiscard]] inline glm::vec3 methodTint(const glm::vec3& base, float fallbackFlag) {
  return fallbackFlag > 0.5f ? kFallbackColour : base;
}

/// Base colour tinted by curvature t in [-1, 1]: red convex, blue concave.
[[nodiscard]] inline glm::vec3 curvatureTint(const glm::vec3& base, float t) {
  const glm::vec3 convex{0.85f, 0.25f, 0.20f}, concave{0.20f, 0.40f, 0.90f};
  return t >= 0 ? glm::mix(base, convex, std::min(t, 1.0f)) : glm::mix(base, concave, std::min(-t, 1.0f));
}

/// RGBA8 image (top row first) of a hit image; A = 255 where there is a hit. `bases`, when given,
/// holds each pixel's base colour in place of options.baseColour.
[[nodiscard]] std::vector<std::uint8_t> shadeCpu(const HitImage& hits, const Camera& camera,
                                                 const ShadingOptions& options = {},
                                                 const std::vector<glm::vec3>* bases = nullptr);

}  // namespace isopoint
