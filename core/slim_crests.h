// Crest lines of a SLIM frame in the image (paper 002 section 4, Fig. 12-13: "blue ridges
// consisting of kmax-maxima and red ravines", computed in the image plane as DeCarlo et al.
// suggest): a ridge pixel's kmax is a local maximum along its own principal direction, a ravine
// pixel's kmin a local minimum along its own, each where that curvature dominates the other and
// passes a threshold. From the blended curvatures of core/slim_render.h slimPixelPrincipal.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "core/ray_extract.h"
#include "core/slim_render.h"

namespace isopoint {

enum class Crest : std::uint8_t { None = 0, Ridge = 1, Ravine = 2 };

struct SlimCrests {
  std::vector<Crest> pixels;  ///< one per pixel of the hit image
  double threshold = 0.0;     ///< the |curvature| a crest pixel reaches (1/mm)
  std::size_t ridges = 0, ravines = 0;
};

/// The default threshold: four times the median over the hits of the larger |principal
/// curvature|, and at least 2 / the model's bounding radius: a body of even curvature (a sphere,
/// a torus's tube) has no crests, nor do the small wiggles of a flat face, and the bends well
/// beyond the body's typical one and tighter than the object (a cube's rounded edges) do.
[[nodiscard]] double slimCrestThreshold(const std::vector<SlimPrincipal>& k, double boundingRadius);

/// Each hit pixel's crest: its curvature compared with the two pixels one step either way along
/// the screen image of its principal direction (both must hold curvatures: a silhouette is no
/// crest). threshold <= 0: slimCrestThreshold with the given bounding radius.
[[nodiscard]] SlimCrests slimCrestLines(const HitImage& hits, const Camera& camera, const std::vector<SlimPrincipal>& k,
                                        double threshold, double boundingRadius);

}  // namespace isopoint
