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

/// Noise (as a fraction of the nominal range) from which the box window is the default (README,
/// "Beyond the paper": where each window won in the bench).
inline constexpr double kBoxWindowNoiseFraction = 0.035;
/// Spacing ratio (largest / smallest) from which the smooth window stays the default under noise
/// too: on 3:1 and 5:1 voxels the box, sized in the largest spacing, spans 15 x 15 x 5 voxels of
/// equal weight and rounds curved parts (README, hard cases).
inline constexpr double kBoxWindowMaxAnisotropy = 2.0;

/// The window `--window auto` takes: the box where the estimated noise `noiseFraction` (of the
/// range) is at least kBoxWindowNoiseFraction on voxels less anisotropic than
/// kBoxWindowMaxAnisotropy, else the smooth window.
[[nodiscard]] inline bool autoWindowIsBox(double noiseFraction, const glm::dvec3& spacing) {
  const double lo = std::min({spacing.x, spacing.y, spacing.z}), hi = std::max({spacing.x, spacing.y, spacing.z});
  return noiseFraction >= kBoxWindowNoiseFraction && hi < kBoxWindowMaxAnisotropy * lo;
}

}  // namespace isopoint
