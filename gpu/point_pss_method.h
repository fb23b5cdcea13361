// The point set surface of a point cloud on the GL backend (paper 001 section 5.2, the grid
// version: core/point_pss.h): the grid, the points and their initial quadrics uploaded once as
// storage buffers. Per frame the points' tangent-plane discs are rasterised first (the nearest
// ball per pixel, point_plane.vert), then one full-screen pass runs kernel/point_pss.glsl per ray.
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
  /// After a draw: per pixel (GL's bottom-up rows) the sorted slot of the ball whose tangent-plane
  /// disc the rasterisation found nearest, -1 where none.
  [[nodiscard]] std::vector<std::int32_t> nearestBallSlots() const;

 private:
  /// Rasterises the planes into planeSlots_ within the current scissor (a tile reads only its own
  /// pixels' slots).
  void drawPlanes(const FrameTargets& targets);

  Program program_, planes_;
  VertexArray vao_;
  Texture planeSlots_, planeDepth_;
  Framebuffer planeTarget_;
  int planeWidth_ = 0, planeHeight_ = 0;
  Buffer points_, cellStart_, ballStart_, balls_, fits_, reach_;
  GLsizei pointCount_ = 0;
  Counters counters_;
  bool shadows_, reflect_;
  ShadingOptions shading_;
};

}  // namespace isopoint::gpu
