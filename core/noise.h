// Robust estimate of the noise in a grid, so the renderer can pick the neighbour window that
// measured best at that noise level (README, "Beyond the paper": noise-aware window).
#pragma once

#include <algorithm>

#include "core/grid.h"

namespace isopoint {

/// Standard deviation of white noise in the grid (value units), estimated from the residual of
/// each interior voxel against the mean of its six neighbours, r = f - mean6(f): for i.i.d. noise
/// of deviation sigma, Var r = sigma^2 (1 + 1/6), and sigma = 1.4826 MAD(r) / sqrt(7/6). The
/// median ignores the minority of voxels where the surface itself curves the field. At most
/// `maxSamples` voxels are read (a regular stride), so a 512^3 CT costs milliseconds.
[[nodiscard]] double estimateNoise(const Grid& grid, std::size_t maxSamples = 1u << 20);

/// The same deviation, and one from the differences of neighbours along each axis (the largest of
/// the three). White noise gives both the same deviation (the residual's variance is
/// sigma^2 (1 + 1/6), a difference's 2 sigma^2, each scaled to sigma); a signal whose detail is a few
/// voxels long, which the residual alone takes for noise (Marschner-Lobb's ripples), changes much
/// more between neighbours along one axis than about their mean over six: the two come apart.
struct NoiseEstimate {
  double deviation = 0;        ///< estimateNoise
  double differenceDeviation = 0;  ///< from the neighbour differences along the axes (the largest)
  /// The deviation where the residuals look like white noise (the two within kWhiteNoiseRatio of
  /// each other), else 0: the detail is signal, and nothing should smooth it.
  [[nodiscard]] double whiteDeviation() const;
};
/// Largest ratio of the two deviations (either way) that still reads as white noise: the noisy
/// synthetic shapes measure 1.00-1.07 (noise 0.01-0.10, 1:1 to 5:1 voxels), Marschner-Lobb 1.45
/// at 41^3 and 1.74 at 64^3, the tooth CT 1.39.
inline constexpr double kWhiteNoiseRatio = 1.25;
[[nodiscard]] NoiseEstimate estimateNoiseAndStructure(const Grid& grid, std::size_t maxSamples = 1u << 20);
inline double NoiseEstimate::whiteDeviation() const {
  if (!(deviation > 0.0) || !(differenceDeviation > 0.0)) return 0.0;
  const double ratio = std::max(deviation, differenceDeviation) / std::min(deviation, differenceDeviation);
  return ratio <= kWhiteNoiseRatio ? deviation : 0.0;
}

/// How sharp the iso-surface's profile is across the lattice: over the lattice edges that cross
/// `iso` along the axis of the largest jump at their lower voxel, the median of the crossing
/// edge's jump over the sum of its own and its two neighbours' along that axis. A step profile
/// f = Phi(-d / sigma) gives 0.44 at sigma = 1 voxel, 0.52 at 0.75, 0.68 at 0.5 and 0.90 at 0.3: its
/// linear crossings are biased by the sub-voxel offset, which the fits turn into rings (the demo).
/// 0 when no edge crosses. At most `maxSamples` voxels are read (a regular stride).
[[nodiscard]] double profileSharpness(const Grid& grid, double iso, std::size_t maxSamples = 1u << 20);

/// Noise (as a fraction of the nominal range) from which the box window is the default (README,
/// "Beyond the paper": where each window won in the bench).
inline constexpr double kBoxWindowNoiseFraction = 0.035;
/// Spacing ratio (largest / smallest) from which the smooth window stays the default under noise
/// too: on 3:1 and 5:1 voxels the box, sized in the largest spacing, spans 15 x 15 x 5 voxels of
/// equal weight and rounds curved parts (README, hard cases).
inline constexpr double kBoxWindowMaxAnisotropy = 2.0;

/// Whether the largest spacing is at least kBoxWindowMaxAnisotropy times the smallest.
[[nodiscard]] inline bool spacingIsAnisotropic(const glm::dvec3& spacing) {
  const double lo = std::min({spacing.x, spacing.y, spacing.z}), hi = std::max({spacing.x, spacing.y, spacing.z});
  return hi >= kBoxWindowMaxAnisotropy * lo;
}

/// The window `--window auto` takes: the box where the estimated noise `noiseFraction` (of the
/// range) is at least kBoxWindowNoiseFraction on voxels less anisotropic than
/// kBoxWindowMaxAnisotropy, else the smooth window.
[[nodiscard]] inline bool autoWindowIsBox(double noiseFraction, const glm::dvec3& spacing) {
  return noiseFraction >= kBoxWindowNoiseFraction && !spacingIsAnisotropic(spacing);
}

}  // namespace isopoint
