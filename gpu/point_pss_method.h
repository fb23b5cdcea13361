// The point set surface of a point cloud on the GL backend (paper 001 section 5.2, the grid
// version: core/point_pss.h): the grid, the points and their initial quadrics uploaded once as
// storage buffers, then one full-screen pass a frame runs kernel/point_pss.glsl per ray.
#pragma once

#include "core/point_pss.h"
#include "gpu/objects.h"
#include "gpu/program.h"
#include "gpu/scene_method.h"

namespace isopoint::gpu {

class PointPssMethod final : public SceneMethod {
 public:
  /// Uploads the model (which may be dropped afterwards); `counters` are reported as the frame's
  /// counts (the build's).
  PointPssMethod(const PointPssModel& model, Counters counters);
  [[nodiscard]] const char* name() const override { return "pss"; }
  void prepareFrame(const Camera&) override {}
  void draw(const FrameTargets& targets) override;
  [[nodiscard]] Counters countFragments(const FrameTargets&) override { return counters_; }

 private:
  Program program_;
  VertexArray vao_;
  Buffer points_, cellStart_, ballStart_, balls_, fits_;
  Counters counters_;
};

}  // namespace isopoint::gpu
