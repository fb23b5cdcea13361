// The renderer's own full-screen passes between the methods' draws and the shading: normalising
// what blending methods accumulated, and resolving exact depth from the hit positions.
#pragma once

#include "gpu/frame_targets.h"
#include "gpu/program.h"

namespace isopoint::gpu {

/// position = sum w p / sum w, normal = normalised sum w n, where anything accumulated
/// (share/shaders/normalise.frag).
class NormalisePass {
 public:
  NormalisePass();
  /// Leaves the extraction framebuffer bound.
  void run(const FrameTargets& targets);

 private:
  Program program_;
  VertexArray vao_;
};

/// Depth of every hit pixel from its position (share/shaders/depth_resolve.frag).
class DepthResolvePass {
 public:
  DepthResolvePass();
  /// Leaves the extraction framebuffer bound.
  void run(const FrameTargets& targets);

 private:
  Program program_;
  VertexArray vao_;
};

}  // namespace isopoint::gpu
