// The deferred shading pass: hit targets -> colour (share/shaders/shade.frag).
#pragma once

#include <map>

#include "core/camera.h"
#include "core/shading.h"
#include "gpu/frame_targets.h"
#include "gpu/program.h"

namespace isopoint::gpu {

class ShadingPass {
 public:
  ShadingPass();
  /// Shades targets' hits into their colour target and waits for the GPU; with reflecting, the
  /// options' reflectivity mixes in the reflection targets' mirror hits.
  void run(const FrameTargets& targets, const Camera& camera, bool reflecting = false);
  void setOptions(const ShadingOptions& options) { options_ = options; }

 private:
  /// The shade.frag variant for a colour map and whether mirror hits mix in, compiled on first use.
  Program& variant(int colourMap, bool reflect);

  ShadingOptions options_;
  std::map<int, Program> variants_;
  VertexArray vao_;
};

}  // namespace isopoint::gpu
