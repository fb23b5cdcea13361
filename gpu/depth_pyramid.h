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
  /// Rebuilds the chain from `position` (xyz the hit, w > 0.5 where hit; width x height): a texel
  /// of level 0 holds the largest view depth along the camera's forward axis over the hits of its
  /// kBlock x kBlock pixels (pixels without a hit count as `empty`), a texel of each level above
  /// the largest of the 2 x 2 texels below it. Along the last row and column a texel also takes
  /// what is left over, so pixel x lies in texel min((x / kBlock) >> L, size_L - 1) of level L.
  /// Reads the camera block bound by the renderer.
  void build(const Texture& position, int width, int height, float empty);
  /// The chain (GL_R32F, levels() levels, nearest filtering) for texelFetch.
  [[nodiscard]] const Texture& texture() const { return texture_; }
  [[nodiscard]] int levels() const { return levels_; }
  /// Level 0's texels per side; level L has max(1, base >> L) (GL's mip sizes).
  [[nodiscard]] int baseWidth() const { return std::max(1, width_ / kBlock); }
  [[nodiscard]] int baseHeight() const { return std::max(1, height_ / kBlock); }

 private:
  Program program_;
  Texture texture_;
  int width_ = 0, height_ = 0, levels_ = 0;
};

}  // namespace isopoint::gpu
