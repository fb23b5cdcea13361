// A SLIM frame on the CPU: every pixel's ray through the double-precision blend of
// core/slim_blend.h (paper 002 section 3), in parallel over rows: `--method slim --backend cpu`,
// the reference gpu/slim_method is tested against.
#pragma once

#include <cstdint>

#include "core/camera.h"
#include "core/ray_extract.h"
#include "core/slim.h"
#include "core/slim_blend.h"

namespace isopoint {

/// Counts of a SLIM frame.
struct SlimFrameStats {
  std::uint64_t hits = 0;
  double meanCurvatureSum = 0.0, gaussianCurvatureSum = 0.0;   ///< over the hits (the report's means)
};

/// The hit image of a SLIM model: positions, and unit normals turned to face the viewer.
[[nodiscard]] HitImage renderSlimCpu(const SlimModel& model, const SlimIndex& index, const Camera& camera,
                                     SlimFrameStats& stats, const ProgressFn& progress = {});

}  // namespace isopoint
