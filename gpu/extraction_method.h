// A way of turning the volume into hit position/normal targets. Methods share the context, the
// camera, the render targets and the shading pass; the PSS slice method is the first, the ray-cast
// and mesh baselines and the SLIM and spline modes plug in the same way.
#pragma once

#include "core/camera.h"
#include "core/ray_extract.h"
#include "gpu/frame_targets.h"

namespace isopoint::gpu {

class ExtractionMethod {
 public:
  virtual ~ExtractionMethod() = default;
  [[nodiscard]] virtual const char* name() const = 0;
  /// Draws into the extraction targets (already bound and cleared) and waits for the GPU.
  virtual void extract(const FrameTargets& targets, const Camera& camera, const ProgressFn& progress) = 0;
  /// After extract() on the same targets and camera: the fragment counts of that pass, found by
  /// a second pass that leaves the targets unchanged (zeros for a method that counts nothing).
  virtual ExtractStats countFragments(const FrameTargets& targets, const Camera& camera) = 0;
};

}  // namespace isopoint::gpu
