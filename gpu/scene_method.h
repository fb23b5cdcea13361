// A way of turning a scene into the frame's hit targets (position, normal, depth). The renderer
// owns the frame: it calls prepareFrame() once per camera, then draw() once per tile with the
// scissor set, then normalises and shades. Every method writes depth, so methods compose in one
// image (drawn one after another into the same targets).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/camera.h"
#include "gpu/frame_targets.h"

namespace isopoint::gpu {

/// A method's named counters for one frame, in its registry order (the report's "fragments").
using Counters = std::vector<std::pair<std::string, std::uint64_t>>;

class SceneMethod {
 public:
  virtual ~SceneMethod() = default;
  [[nodiscard]] virtual const char* name() const = 0;
  /// Once per frame and camera, before any draw: CPU work (slices, sample budgets) and uploads.
  virtual void prepareFrame(const Camera& camera) = 0;
  /// Draws into the bound targets, within the renderer's scissor, with the camera block bound.
  /// Writes hit position, normal and depth, or, when blends(), weighted sums into the
  /// accumulation targets as well (the renderer normalises them after the last draw).
  virtual void draw(const FrameTargets& targets) = 0;
  /// True when draw() accumulates (splatting, SLIM's second stage).
  [[nodiscard]] virtual bool blends() const { return false; }
  /// True when draw() also traces mirror rays into the reflection targets (never with blends()).
  [[nodiscard]] virtual bool reflects() const { return false; }
  /// True when the depth draw() writes is the hit's own; false when it is only near it (the PSS
  /// writes its slice's depth), and the renderer then resolves depth from the hit positions.
  [[nodiscard]] virtual bool exactDepth() const { return true; }
  /// After the frame's draws on the same targets and camera: the counts of that frame, from a
  /// second pass that leaves the targets unchanged (empty for a method that counts nothing).
  [[nodiscard]] virtual Counters countFragments(const FrameTargets& /*targets*/) { return {}; }
};

}  // namespace isopoint::gpu
