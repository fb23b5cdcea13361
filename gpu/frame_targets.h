// The render targets every method writes and the shading pass reads: hit position and normal
// (RGBA32F), depth, the shaded colour (RGBA8), and two additive RGBA32F accumulation targets for
// methods that blend (sum of w p and w, sum of w n), normalised into position and normal. A
// method that traces mirror rays (the point PSS's --reflect) does not blend, and its reflected
// hits' position and normal go to those two targets instead (bindExtractionWithReflection).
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
  /// Binds the extraction framebuffer with the reflection targets as colour attachments 2 and 3.
  void bindExtractionWithReflection() const;
  /// Binds the colour framebuffer for the shading pass.
  void beginShading() const;
  /// Clears the accumulation targets (once per frame, before the first blending draw).
  void clearAccumulation() const;
  /// Binds the accumulation framebuffer (its colours, and the extraction depth to test against).
  void bindAccumulation() const;
  /// Binds a framebuffer holding only the extraction depth (for the depth resolve).
  void bindDepthOnly() const;
  [[nodiscard]] const Texture& accumulatedPosition() const { return accumPosition_; }
  [[nodiscard]] const Texture& accumulatedNormal() const { return accumNormal_; }
  /// The mirror rays' hits (w = 1 where one met the surface): the accumulation targets' storage.
  [[nodiscard]] const Texture& reflectedPosition() const { return accumPosition_; }
  [[nodiscard]] const Texture& reflectedNormal() const { return accumNormal_; }
  [[nodiscard]] const Texture& position() const { return position_; }
  /// The framebuffer the shading pass writes (the viewer blits it to its window).
  [[nodiscard]] GLuint colourFramebuffer() const { return shade_.id(); }
  [[nodiscard]] const Texture& normal() const { return normal_; }
  /// Reads position and normal back (top row first), and the reflected hits with withReflection.
  [[nodiscard]] HitImage readHits(bool withReflection = false) const;
  /// Reads the shaded colour back as RGBA8 (top row first).
  [[nodiscard]] std::vector<std::uint8_t> readColour() const;
  /// Replaces the shaded colour (RGBA8, top row first; a composite of several surfaces).
  void writeColour(std::vector<std::uint8_t> rgba) const;

 private:
  int width_, height_;
  Texture position_, normal_, depth_, colour_, accumPosition_, accumNormal_;
  Framebuffer extract_, extractReflect_, shade_, accumulate_, depthOnly_;
};

}  // namespace isopoint::gpu
