// The render targets every method writes and the shading pass reads: hit position and normal
// (RGBA32F), depth, and the shaded colour (RGBA8).
#pragma once

#include <cstdint>
#include <vector>

#include "core/ray_extract.h"
#include "gpu/objects.h"

namespace isopoint::gpu {

class FrameTargets {
 public:
  FrameTargets(int width, int height);
  [[nodiscard]] int width() const { return width_; }
  [[nodiscard]] int height() const { return height_; }
  /// Binds the extraction framebuffer and clears position, normal (to 0) and depth (to 1).
  void beginExtraction() const;
  /// Binds the extraction framebuffer as it is (for a second pass over the same depth).
  void bindExtraction() const;
  /// Binds the colour framebuffer for the shading pass.
  void beginShading() const;
  [[nodiscard]] const Texture& position() const { return position_; }
  /// The framebuffer the shading pass writes (the viewer blits it to its window).
  [[nodiscard]] GLuint colourFramebuffer() const { return shade_.id(); }
  [[nodiscard]] const Texture& normal() const { return normal_; }
  /// Reads position and normal back (top row first).
  [[nodiscard]] HitImage readHits() const;
  /// Reads the shaded colour back as RGBA8 (top row first).
  [[nodiscard]] std::vector<std::uint8_t> readColour() const;

 private:
  int width_, height_;
  Texture position_, normal_, depth_, colour_;
  Framebuffer extract_, shade_;
};

}  // namespace isopoint::gpu
