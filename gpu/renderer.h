// One frame: extraction by a method into the shared targets, then the shading pass.
#pragma once

#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "core/ray_extract.h"
#include "gpu/context.h"
#include "gpu/extraction_method.h"
#include "gpu/frame_targets.h"
#include "gpu/shading.h"

namespace isopoint::gpu {

/// What a frame produced, with GPU stage times measured around glFinish.
struct FrameResult {
  HitImage hits;
  std::vector<std::uint8_t> rgba;  ///< shaded, top row first
  double compileMs = 0;  ///< warm-up draw scissored to one pixel: the driver's shader JIT
  double extractMs = 0, shadeMs = 0;
};

class Renderer {
 public:
  Renderer(Context& context, int width, int height);
  /// Renders one frame with the method (reading back hits and colour).
  [[nodiscard]] FrameResult render(ExtractionMethod& method, const Camera& camera, const ProgressFn& progress = {});
  /// After render() with the same method and camera: its fragment counts, from a second pass.
  [[nodiscard]] ExtractStats countFragments(ExtractionMethod& method, const Camera& camera);

  // A frame in pieces, so that an interactive caller can poll its events between them: clear,
  // extract any number of scissored tiles (each pixel's result is independent of the others: the
  // same image as one render()), then shade. No warm-up draw: the caller's first frame pays it.
  void beginTiles();
  /// Extracts the pixels x0 <= x < x1, y0 <= y < y1 (GL's bottom-up rows); returns milliseconds.
  double extractTile(ExtractionMethod& method, const Camera& camera, int x0, int y0, int x1, int y1);
  /// Shades the extracted targets; returns milliseconds.
  double shadeTiles(const Camera& camera);
  [[nodiscard]] const FrameTargets& targets() const { return targets_; }
  void setShading(const ShadingOptions& options) { shading_.setOptions(options); }

 private:
  FrameTargets targets_;
  ShadingPass shading_;
};

}  // namespace isopoint::gpu
