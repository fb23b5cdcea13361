// The farthest first hit over square blocks of pixels, at every power-of-two block size: a
// max-reduction mip chain of the view depth of a position target's hits (share/shaders/
// depth_pyramid.comp). A draw that lies wholly behind the farthest hit under its footprint can
// be left out before it is rasterised (SLIM's stage 2, gpu/slim_method.cpp).
#pragma once

#include <algorithm>

#include "gpu/objects.h"
#include "gpu/program.h"

namespace isopoint::gpu {

class DepthPyramid {
 public:
  DepthPyramid();
  /// Pixels per side of a level-0 texel's block.
  static constexpr int kBlock = 4;
  /// The levels: level 4's texels hold 64-pixel blocks, of which a footprint up to about 190
  /// pixels wide reads at most 4 x 4 (share/shaders/slim.vert); wider ones are not culled.
  static constexpr int kLevels = 5;
  /// Level-0 texels per side of a compute workgroup's tile: the tile holds whole texels of every
  /// level, so one dispatch builds the chain.
  static constexpr int kTile = 1 << (kLevels - 1);
  /// Rebuilds the chain from `position` (xyz the hit, w > 0.5 where hit; width x height): a texel
  /// of level 0 holds the largest view depth along the camera's forward axis over the hits of its
  /// kBlock x kBlock pixels (pixels without a hit, and past the window's edge, count as `empty`),
  /// a texel of each level above the largest of the 2 x 2 texels below it. Pixel x lies in texel
  /// (x / kBlock) >> L of level L; level 0 is a whole number of tiles per side.
  /// Reads the camera block bound by the renderer.
  void build(const Texture& position, int width, int height, float empty);
  /// The chain (GL_R32F, levels() levels, nearest filtering) for texelFetch.
  [[nodiscard]] const Texture& texture() const { return texture_; }
  [[nodiscard]] int levels() const { return kLevels; }
  /// Level 0's texels per side (level L: baseWidth() >> L).
  [[nodiscard]] int baseWidth() const { return tiles(width_) * kTile; }
  [[nodiscard]] int baseHeight() const { return tiles(height_) * kTile; }

 private:
  [[nodiscard]] static int tiles(int pixels) { return std::max(1, (pixels + kBlock * kTile - 1) / (kBlock * kTile)); }
  Program program_;
  Texture texture_;
  int width_ = 0, height_ = 0;
};

}  // namespace isopoint::gpu
