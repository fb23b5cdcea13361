// Per-voxel fields derived from a grid: the gradient and the feature measure that decides which
// fragments are worth projecting (paper 001, section 5.1).
#pragma once

#include <cmath>
#include <vector>

#include <glm/glm.hpp>

#include "core/grid.h"

namespace isopoint {

/// Which surface is extracted: an iso-surface f = v, or the surface of high gradient magnitude.
enum class SurfaceKind { Iso, Gradient };

/// The surface the user asked for, with the feature threshold tau in absolute units.
struct SurfaceSpec {
  SurfaceKind kind = SurfaceKind::Iso;
  double iso = 0.5;        ///< iso-value v (absolute units), for SurfaceKind::Iso
  double threshold = 0.5;  ///< Iso: fragments need |v - f| <= threshold; Gradient: |grad f|^2/max^2 >= threshold
};

/// Gradient by central differences filtered with a Sobel kernel ([-1,0,1]/(2 s) along the axis,
/// [1,2,1]/4 across it), in value units per mm; borders clamp.
[[nodiscard]] std::vector<glm::vec3> sobelGradient(const Grid& grid);

/// The volume smoothed by the 3x3x3 binomial filter ([1 2 1]/4 per axis, borders clamp): the fair
/// ray-cast competitor on noisy data (`--smooth`, any method).
[[nodiscard]] Grid binomialSmooth(const Grid& grid);

/// Otsu's threshold of the finite values' 256-bin histogram (the value between the two classes
/// that maximises the between-class variance: air against tissue on CT); the minimum for a
/// constant grid.
[[nodiscard]] double otsuThreshold(const Grid& grid);

/// Largest gradient magnitude in the field (0 for a constant grid).
[[nodiscard]] double maxGradientNorm(const std::vector<glm::vec3>& gradient);

/// Feature measure of paper 001, section 5.1, at one point: |v - f| for an iso-surface,
/// |grad f|^2 / max |grad f|^2 for a gradient surface.
[[nodiscard]] inline double featureAt(const SurfaceSpec& surface, double value, const glm::dvec3& gradient,
                                      double maxGradient) {
  if (surface.kind == SurfaceKind::Iso) return std::abs(surface.iso - value);
  return maxGradient > 0 ? glm::dot(gradient, gradient) / (maxGradient * maxGradient) : 0.0;
}

/// True when a feature measure passes the threshold of the surface.
[[nodiscard]] inline bool featurePasses(double feature, const SurfaceSpec& surface) {
  return surface.kind == SurfaceKind::Iso ? feature <= surface.threshold : feature >= surface.threshold;
}

}  // namespace isopoint
