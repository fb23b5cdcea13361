// The point set surface of a point cloud on the GL backend (paper 001 section 5.2, the grid
// version: core/point_pss.h): the grid, the points and their initial quadrics uploaded once as
// storage buffers, then one full-screen pass a frame runs kernel/point_pss.glsl per ray.
#pragma once

#include "core/point_pss.h"
#include "core/shading.h"
#include "gpu/objects.h"
#include "gpu/program.h"
#include "gpu/scene_method.h"

namespace isopoint::gpu {

class PointPssMethod final : public SceneMethod {
 public:
  /// Uploads the model (which may be dropped afterwards); `counters` are reported as the frame's
  /// counts (the build's).
  /// With `shadows`, every hit traces a shadow ray towards the directional light of `shading`;
  /// with `reflect`, its mirror ray into the reflection targets as well.
  PointPssMethod(const PointPssModel& model, Counters counters, bool shadows = false, bool reflect = false,
                 const ShadingOptions& shading = {});
  [[nodiscard]] const char* name() const override { return "pss"; }
  /// The light's direction follows the camera (it is given relative to the view).
  void prepareFrame(const Camera& camera) override;
  void draw(const FrameTargets& targets) override;
  [[nodiscard]] Counters countFragments(const FrameTargets&) override { return counters_; }
  [[nodiscard]] bool reflects() const override { return reflect_; }

 private:
  Program program_;
  VertexArray vao_;
  Buffer points_, cellStart_, ballStart_, balls_, fits_, reach_;
  Counters counters_;
  bool shadows_, reflect_;
  ShadingOptions shading_;
};

}  // namespace isopoint::gpu
