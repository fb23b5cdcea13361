// The fastest view of a point cloud: surface splatting (Zwicker et al. 2001 as Botsch et al. 2005
// run it on the GPU) with discs oriented by the normals - a visibility pass, Gaussian-weighted
// accumulation, the renderer's normalisation - or, without normals, opaque round sprites shaded
// as spheres (share/shaders/points.*).
#pragma once

#include "core/point_cloud.h"
#include "gpu/program.h"
#include "gpu/scene_method.h"

namespace isopoint::gpu {

class PointSplatMethod final : public SceneMethod {
 public:
  /// Uploads positions (and normals); `radius` is the splat radius in mm.
  PointSplatMethod(const PointCloud& cloud, double radius);
  [[nodiscard]] const char* name() const override { return "points"; }
  void prepareFrame(const Camera&) override {}
  void draw(const FrameTargets& targets) override;
  [[nodiscard]] bool blends() const override { return oriented_; }
  /// The points drawn (every splat is drawn each frame).
  [[nodiscard]] Counters countFragments(const FrameTargets&) override { return {{"points", count_}}; }

 private:
  Program program_;
  VertexArray vao_;
  Buffer positions_, normals_;
  GLsizei count_;
  bool oriented_;
  float radius_;
};

}  // namespace isopoint::gpu
