// Paper 000's budget sampling drawn on the shared targets: every patch's pre-computed samples are
// uploaded once (position and normal, in sample order); each frame the selector (core/spline_select.h)
// picks a prefix per patch and its point size, and the prefixes are drawn as GL_POINTS of that
// size, one multi-draw per size (share/shaders/spline_points.*). The uniform (u, v) baseline
// (--spline-sampling uniform) makes and uploads its grids each frame instead.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "core/spline_select.h"
#include "gpu/program.h"
#include "gpu/scene_method.h"

namespace isopoint::gpu {

class SplineMethod final : public SceneMethod {
 public:
  enum class Sampling { Budget, Uniform };
  /// `budget`: points per frame; `sizeOffset`: drawn at d + offset (the hole test's d - 1).
  /// `samples`: presamplePatches of the set (empty for the uniform baseline); `round`: discs of
  /// diameter d instead of squares of side d.
  SplineMethod(std::shared_ptr<const PatchSet> set, std::vector<PatchSamples> samples, std::uint64_t budget, int sizeOffset,
               Sampling sampling = Sampling::Budget, bool round = false);
  [[nodiscard]] const char* name() const override { return "spline"; }
  void prepareFrame(const Camera& camera) override;
  void draw(const FrameTargets& targets) override;
  [[nodiscard]] Counters countFragments(const FrameTargets&) override;
  /// The last frame's choice (for the uniform baseline: its counts and sizes) and the time the choice took.
  [[nodiscard]] const SplineFrame& frame() const { return frame_; }
  [[nodiscard]] double selectMs() const { return selectMs_; }
  /// The last frame's covering radii in pixels (zero for the uniform baseline).
  [[nodiscard]] SplineBound bound() const { return sampling_ == Sampling::Budget ? selector_.bound() : SplineBound{}; }
  [[nodiscard]] std::uint64_t sampleCount() const { return sampleCount_; }

 private:
  void upload(const SamplePoints& points);
  std::shared_ptr<const PatchSet> set_;
  std::vector<PatchSamples> samples_;
  SampleRegions regions_;
  BudgetSelector selector_;  // refers to samples_ and regions_
  Sampling sampling_;
  std::uint64_t budget_, sampleCount_ = 0;
  int sizeOffset_;
  bool round_;  ///< --point-shape round: discs (sprites, for gl_PointCoord)
  double selectMs_ = 0;
  SplineFrame frame_;
  std::vector<GLint> offsets_;  ///< each range's first sample in the buffer (regions; patches for the baseline)
  Program program_;
  VertexArray vao_;
  Buffer vertices_;
};

}  // namespace isopoint::gpu
