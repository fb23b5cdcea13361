// Level of detail for a SLIM frame (paper 002 section 3: the hierarchy cut per frame): down the
// tree from the root, a coarse cover surfel (core/slim_fit.h) stands for its whole subtree where
// its surface departs from its leaves' by at most a pixel threshold on screen. The GL method
// (gpu/slim_method) and the CPU reference draw the same cut, so the two backends agree.
#pragma once

#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "core/point_cloud.h"
#include "core/slim.h"

namespace isopoint {

/// --lod's default: a cover stands for its subtree where its deviation (slimCoverDeviations)
/// projects to at most this many pixels.
inline constexpr double kSlimLodPixels = 0.5;

/// Samples of a leaf's own surface a cover is fitted to and measured against: the point above
/// its centre and six around it at half its alpha-ball, each with the surface's unit normal.
inline constexpr std::uint32_t kSlimLeafSamples = 7;
void sampleSlimLeaf(const Surfel& leaf, PointCloud& out);

/// Per surfel, how far a cover's surface lies from its leaves' (mm), both ways: the leaves'
/// samples off the cover's surface (|w - poly(u, v)| in its frame), and points of the cover's
/// surface over its alpha-ball off the surface of a leaf whose alpha-ball holds them, or past
/// every leaf's alpha-ball (where the cover overhangs what it stands for); 0 for leaves and the root.
[[nodiscard]] std::vector<double> slimCoverDeviations(const SlimModel& model);

/// Whether a cover at `centre` whose surface deviates by `deviation` stands for its subtree: the
/// deviation projects to at most `pixels` pixels there (core/camera.h pixelScale). pixels <= 0:
/// never, every leaf is drawn.
[[nodiscard]] bool slimCoverStands(const Camera& camera, const glm::dvec3& centre, double deviation, double pixels);

/// The surfels a frame of `camera` draws: the leaves, with each subtree under a cover surfel
/// (Surfel::cover) that stands replaced by that cover (the first such surfel down from the
/// root). A flat model's leaves; a model without covers (version 1 files) draws every leaf.
[[nodiscard]] std::vector<int> slimLodCut(const SlimModel& model, const std::vector<double>& deviations, const Camera& camera,
                                          double pixels);

}  // namespace isopoint
