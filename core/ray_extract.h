// The per-pixel slice logic of the GPU renderer, run on the CPU in double precision: the oracle
// the GPU image is compared against, and `--backend cpu`.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include <glm/glm.hpp>

#include "core/camera.h"
#include "core/occupancy.h"
#include "core/pss.h"

namespace isopoint {

/// Fragment counts of one extraction (the same counters on CPU and GPU).
struct ExtractStats {
  std::uint64_t fragments = 0;      ///< slice samples in occupied bricks that were not behind a hit
  std::uint64_t candidates = 0;     ///< of those, passing the feature threshold
  std::uint64_t projected = 0;      ///< of those, completing at least one projection
  std::uint64_t projections = 0;    ///< projections run in all (restarts included)
  std::uint64_t hits = 0;           ///< accepted intersections
  std::uint64_t guardRejected = 0;  ///< accepted by epsilon, rejected by the consistency guard
};

/// Per-pixel result of an extraction; row 0 is the top row of the image.
struct HitImage {
  int width = 0, height = 0;
  std::vector<glm::vec4> position;  ///< xyz world mm of the hit, w = 1 where there is a hit
  std::vector<glm::vec4> normal;    ///< xyz unit normal facing the viewer, w = 0
  [[nodiscard]] bool hit(int x, int y) const { return position[std::size_t(y) * width + x].w > 0.5f; }
  [[nodiscard]] std::size_t hitCount() const;
};

/// The per-fragment candidate test of the slice passes: the feature threshold of paper 001
/// (section 5.1) and, for iso-surfaces, the distance band |v - f(r)| / |grad f(r)| <= band.
[[nodiscard]] bool isCandidate(const PssVolume& vol, const PssConstants& c, const glm::dvec3& r);

/// Called with the fraction done; may be empty.
using ProgressFn = std::function<void(double)>;

/// Slices front to back per pixel ray: at each slice point in an occupied brick that passes the
/// feature threshold run pssRayStep; the first hit ends the ray (the GPU's depth test).
[[nodiscard]] HitImage extractCpu(const PssVolume& vol, const PssParams& params, const Camera& camera,
                                  const BrickOccupancy& occupancy, const SlicePlan& plan, ExtractStats& stats,
                                  const ProgressFn& progress = {});

}  // namespace isopoint
