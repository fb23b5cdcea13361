// The baseline users would pick instead of a PSS: first-hit iso-surface ray casting through the
// trilinearly interpolated volume (what VTK's ISOSURFACE_BLEND and most medical viewers do), with
// the crossing refined by bisection, the normal from the interpolated gradient, and empty bricks
// skipped. CPU twin of share/shaders/raycast.frag.
#pragma once

#include <limits>
#include <vector>

#include <glm/glm.hpp>

#include "core/camera.h"
#include "core/fields.h"
#include "core/grid.h"
#include "core/occupancy.h"
#include "core/ray_extract.h"

namespace isopoint {

struct RaycastParams {
  double step = 0.5;    ///< march step in voxels of the smallest spacing
  int bisections = 10;  ///< refinement steps once a crossing is bracketed
};

/// The trilinear interpolation of the voxels' gradient at world point p (the ray caster's normal,
/// unnormalised; borders clamp).
[[nodiscard]] glm::dvec3 trilinearGradientAt(const Grid& grid, GradientView gradient, const glm::dvec3& p);

/// The march's sample nearest the iso-value: the smallest |f - iso| over the samples in bricks the
/// iso-value crosses and its ray parameter (absValue infinite when no sample was taken).
struct RayApproach {
  double t = 0.0, absValue = std::numeric_limits<double>::infinity();
};

/// First crossing of the iso-value along a ray inside the box and before the ray parameter
/// `tMax`, or false; `closest`, when given, receives the march's sample nearest the iso-value
/// (share/shaders/raycast_march.glsl marchClosestT / marchClosestAbs).
[[nodiscard]] bool raycastFirstHit(const Grid& grid, GradientView gradient, const BrickOccupancy& occupancy,
                                   double iso, const RaycastParams& params, const Ray& ray, glm::dvec3& hit,
                                   glm::dvec3& normal, double tMax = 1e300, RayApproach* closest = nullptr);

/// Every pixel of the camera, in parallel.
[[nodiscard]] HitImage raycastCpu(const Grid& grid, GradientView gradient, const BrickOccupancy& occupancy,
                                  double iso, const RaycastParams& params, const Camera& camera);

}  // namespace isopoint
