// How GL_POINTS rasterise. A core context draws every point as a sprite: the pixels whose centres
// lie in the square of side gl_PointSize centred on the vertex, any size, with gl_PointCoord. A
// compatibility context can also draw the legacy rule (GL_POINT_SPRITE off, paper 000's GL
// points): an integer width, the square centred on the vertex's pixel (odd) or on the pixel
// corner nearest it (even): for an integer size the same pixels as the sprite but for ties at a
// pixel's edge. llvmpipe rasterises legacy points as rectangles, without the four edge planes of
// a sprite: the teapot's 90 000 points of size 3 drew in 20-30 % less time (README, spline), the
// SLIM's stage points (sized in whole pixels for it) 15-20 % at 256^2.
#pragma once

namespace isopoint::gpu {

enum class PointRule {
  Sprite,  ///< fractional sizes, gl_PointCoord
  Legacy,  ///< integer sizes only; a sprite where the context has no legacy points (core profile)
};

/// Sets the rule the next GL_POINTS draws use in the current context.
void usePointRule(PointRule rule);

/// Whether the current context draws PointRule::Legacy as legacy points (a compatibility profile).
[[nodiscard]] bool legacyPointsAvailable();

}  // namespace isopoint::gpu
