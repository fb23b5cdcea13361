// Several surfaces in one image: each rendered alone into its own layer (hits and shaded colour),
// then composited per pixel front to back by depth with each surface's opacity.
#pragma once

#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "core/ray_extract.h"
#include "core/shading.h"

namespace isopoint {

/// One --surface: an iso-surface with its colour and opacity, composited with the others in depth order.
struct SurfaceLayer {
  double iso = 0;
  glm::vec3 colour = kBaseColour;
  double opacity = 1.0;
};

/// One surface's frame.
struct SurfaceImage {
  const HitImage* hits = nullptr;
  const std::vector<std::uint8_t>* rgba = nullptr;  ///< shaded, A = 255 where hit
  double opacity = 1.0;                            ///< in [0, 1]
};

struct Composite {
  std::vector<std::uint8_t> rgba;
  HitImage front;  ///< the nearest hit of any layer per pixel (the EXR's and the metrics' surface)
};

/// Per pixel, the layers' hits sorted by eye depth and blended front to back (C = sum a_i c_i
/// prod_{j<i} (1 - a_j), the rest of the light from the background): an opaque front layer gives
/// exactly its own pixel; a pixel no layer hits keeps the first layer's background.
[[nodiscard]] Composite compositeSurfaces(const std::vector<SurfaceImage>& layers, const Camera& camera,
                                          const glm::vec3& background);

}  // namespace isopoint
