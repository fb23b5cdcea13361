// Robust estimate of the noise in a grid, so the renderer can pick the neighbour window that
// measured best at that noise level (README, "Beyond the paper": noise-aware window).
#pragma once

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

}  // namespace isopoint
