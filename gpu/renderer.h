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

 private:
  FrameTargets targets_;
  ShadingPass shading_;
};

}  // namespace isopoint::gpu
