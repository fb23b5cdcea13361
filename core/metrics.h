// Error of an extracted image against the analytic truth of a synthetic scene.
#pragma once

#include <cstddef>

#include "core/camera.h"
#include "core/grid.h"
#include "core/point_cloud.h"
#include "core/ray_extract.h"
#include "core/shapes.h"

namespace isopoint {

/// Accuracy of one image; distances in the scene's length unit (voxels of the smallest spacing for
/// volumes, mm for point clouds).
struct ImageError {
  double rmsVox = 0, p95Vox = 0, maxVox = 0;
  double biasVox = 0;  ///< mean signed distance (positive outside the truth): the systematic part of rmsVox
  double normalMeanDeg = 0;
  double coverage = 0;      ///< pixels whose ray meets the true surface in the box that also have a hit
  double falseHitRate = 0;  ///< hits more than one voxel from the true surface, or on a ray that misses it
  std::size_t truthPixels = 0, hitPixels = 0, falseHits = 0;
};

/// Compares every hit with the truth: distance to the surface, angle between normals (unsigned),
/// and per-pixel coverage from the true ray-surface crossing inside the volume box.
/// Lengths are divided by `unit`; coverage counts true crossings inside `box`.
[[nodiscard]] ImageError measureError(const HitImage& image, const Camera& camera, const Bounds& box, double unit,
                                      const Shape& truth);
/// The same for a volume: its voxel centres' box, its smallest spacing.
[[nodiscard]] ImageError measureError(const HitImage& image, const Camera& camera, const Grid& grid, const Shape& truth);

/// An image against a reference image of the same camera and size (the spline mode's points against
/// its dense tessellation).
struct ReferenceError {
  std::size_t referencePixels = 0;  ///< pixels the reference hits
  std::size_t holes = 0;            ///< of those, the ones the image leaves empty or sees through
  /// Of the holes, those the image fills with a farther surface (a gap in a closed model shows its
  /// inside): the hit is behind the reference's point at that pixel and further than the window
  /// from every reference point around it.
  std::size_t seeThrough = 0;
  double coverage = 0;              ///< 1 - holes / referencePixels
  double meanPx = 0, maxPx = 0;     ///< over the image's hits: distance to the reference surface in pixels (at its scale)
};
/// For every hit of `image`, the distance from its point to the nearest reference point within
/// `windowPx` pixels (a splat drawn over a silhouette is measured against the surface it stands
/// for, not the background behind it), divided by the pixel scale there (core/camera.h pixelScale).
/// A hit with no reference point in its window counts as windowPx + 1 pixels.
[[nodiscard]] ReferenceError compareWithReference(const HitImage& image, const HitImage& reference, const Camera& camera,
                                                  int windowPx);

/// Count of pixels with a non-finite value in any channel of the hit image.
[[nodiscard]] std::size_t countNonFinite(const HitImage& image);

/// Ray parameters where a ray enters and leaves a box; false when it misses.
[[nodiscard]] bool rayBox(const Ray& ray, const glm::dvec3& lo, const glm::dvec3& hi, double& t0, double& t1);

}  // namespace isopoint
