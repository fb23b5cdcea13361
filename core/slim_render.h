// A SLIM frame on the CPU: every pixel's ray through the double-precision blend of
// core/slim_blend.h (paper 002 section 3), in parallel over rows: `--method slim --backend cpu`,
// the reference gpu/slim_method is tested against.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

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

/// Which blended curvature a colour map shows (paper 002 section 4: from the blended second derivatives).
enum class SlimCurvature { Mean, Gaussian, Max };

/// The blended curvature (H, K or k_max; convex positive) of each pixel's ray at `hits`' pixels
/// (the frame of the same model and camera, GPU or CPU), NaN where the CPU ray finds no blended
/// hit or the pixel has none. In parallel over rows.
[[nodiscard]] std::vector<double> slimPixelCurvature(const SlimModel& model, const SlimIndex& index, const Camera& camera,
                                                     const HitImage& hits, SlimCurvature which);

/// A pixel's blended principal curvatures (convex positive) and the direction of the larger.
struct SlimPrincipal {
  double kMax = std::nan(""), kMin = std::nan("");  ///< NaN where the pixel has no blended hit
  glm::dvec3 maxDirection{0.0};                     ///< unit, tangent to the surface
};

/// slimPixelCurvature's pass, keeping both principal curvatures and the direction of kmax.
[[nodiscard]] std::vector<SlimPrincipal> slimPixelPrincipal(const SlimModel& model, const SlimIndex& index, const Camera& camera,
                                                            const HitImage& hits);

/// The hit image of a SLIM model: positions, and unit normals turned to face the viewer.
[[nodiscard]] HitImage renderSlimCpu(const SlimModel& model, const SlimIndex& index, const Camera& camera,
                                     SlimFrameStats& stats, const ProgressFn& progress = {});

}  // namespace isopoint
