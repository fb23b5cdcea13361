// SLIM on the GL backend (paper 002 section 3): the leaf surfels in an SSBO, drawn as
// camera-facing quads in two stages - the alpha-shrunk regions with the depth test (the first
// intersection per pixel), then the full balls, additive into the accumulation targets (the
// blended position and gradient), normalised by the renderer (share/shaders/slim.*). The CPU
// reference is core/slim_render.h.
#pragma once

#include "core/slim.h"
#include "gpu/program.h"
#include "gpu/scene_method.h"

namespace isopoint::gpu {

class SlimMethod final : public SceneMethod {
 public:
  /// Uploads the model's leaves; `counters` are reported as the frame's counts (the build's).
  SlimMethod(const SlimModel& model, Counters counters);
  [[nodiscard]] const char* name() const override { return "slim"; }
  /// Sorts the leaves front to back for this camera (the depth test then rejects hidden quads early).
  void prepareFrame(const Camera& camera) override;
  void draw(const FrameTargets& targets) override;
  [[nodiscard]] bool blends() const override { return true; }
  [[nodiscard]] Counters countFragments(const FrameTargets&) override { return counters_; }

 private:
  Program stage1_, stage2_;
  VertexArray vao_;
  Buffer surfels_, order_;
  std::vector<glm::vec3> centres_;
  GLsizei count_ = 0;
  Counters counters_;
};

}  // namespace isopoint::gpu
