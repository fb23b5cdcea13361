// Whether a ball is drawn as a GL point sprite over its window-pixel bounds, or must be a quad.
// On llvmpipe a primitive costs its 4 x 4 pixel blocks, and a small quad's two triangles each
// touch most of its blocks: a point touches them once and runs the vertex shader once. But GL
// clips a point whole when its centre leaves the view, and its size has a limit, so only balls
// well inside the window and small on screen qualify. The bounds are camera.glsl's
// ballPixelBounds (the same planes), as SLIM's point sprites use them (share/shaders/slim.vert).
#pragma once

#include <glm/glm.hpp>

#include "core/camera.h"

namespace isopoint::gpu {

/// The widest point sprite drawn (pixels): wider balls are drawn as quads, whose cost per
/// primitive is then small beside their fragments'.
inline constexpr double kMaxPointSpritePixels = 64.0;

/// A ball of radius `radius` about `centre` lies in front of the near plane, its pixel bounds lie
/// inside the window by a pixel (so a point centred in them is never clipped), and they span at
/// most kMaxPointSpritePixels.
[[nodiscard]] bool ballDrawsAsPoint(const Camera& camera, const glm::dvec3& centre, double radius);

}  // namespace isopoint::gpu
