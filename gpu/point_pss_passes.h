// The paper's multi-pass PSS of a point cloud on the GL backend (paper 001 section 5.2,
// `--point-pss passes`): per frame an intersection pass of view-aligned discs of radius b, then per
// projection a covariance pass of discs of radius 2h blended into float targets, a normal pass
// (inverse power), a system pass of discs blended into four float targets and a solve pass; a
// last pass resolves the rays into the frame's targets. The initial quadrics are the grid
// version's (core/point_pss.h), fitted once on the CPU where the paper renders one quad.
#pragma once

#include <memory>

#include "core/point_pss.h"
#include "gpu/objects.h"
#include "gpu/program.h"
#include "gpu/scene_method.h"

namespace isopoint::gpu {

class PointPssPassesMethod final : public SceneMethod {
 public:
  /// Uploads the points and their quadrics; throws std::invalid_argument for more than 2^24
  /// points (a slot travels as a float through the targets).
  PointPssPassesMethod(const PointPssModel& model, Counters counters);
  ~PointPssPassesMethod() override;
  [[nodiscard]] const char* name() const override { return "pss"; }
  void prepareFrame(const Camera&) override {}
  void draw(const FrameTargets& targets) override;
  [[nodiscard]] Counters countFragments(const FrameTargets&) override { return counters_; }

 private:
  struct Passes;  // the programs and the per-size textures and framebuffers
  std::unique_ptr<Passes> p_;
  PointPssParams params_;
  GLsizei points_ = 0;
  Counters counters_;
};

}  // namespace isopoint::gpu
