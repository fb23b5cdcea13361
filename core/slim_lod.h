// Level of detail for a SLIM frame (paper 002 section 3: the hierarchy cut per frame): down the
// tree from the root, a coarse cover surfel whose ball projects to at most a pixel threshold
// stands for its whole subtree. The GL method (gpu/slim_method) and the CPU reference draw the
// same cut, so the two backends still agree.
#pragma once

#include <vector>

#include "core/camera.h"
#include "core/slim.h"

namespace isopoint {

/// --lod's default: a cover stands for its subtree where its ball's radius projects to at most
/// this many pixels (README "SLIM": chosen by the measured coverage and error).
inline constexpr double kSlimLodPixels = 4.0;

/// Whether an internal (cover) surfel of ball (centre, radius) is drawn in place of its subtree:
/// its radius projects to at most `pixels` pixels at its centre (core/camera.h pixelScale).
/// pixels <= 0: never, every leaf is drawn.
[[nodiscard]] bool slimCoverStands(const Camera& camera, const glm::dvec3& centre, double radius, double pixels);

/// The surfels a frame of `camera` draws: the leaves, with each subtree under a cover surfel
/// (Surfel::cover) that stands replaced by that cover (the first such surfel down from the
/// root). A flat model's leaves; a model without covers (version 1 files) draws every leaf.
[[nodiscard]] std::vector<int> slimLodCut(const SlimModel& model, const Camera& camera, double pixels);

}  // namespace isopoint
