// The per-pixel slice logic of the GPU renderer, run on the CPU in double precision: the oracle
// the GPU image is compared against, and `--backend cpu`.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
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
  /// Ray steps ended by each kernel::STATUS_* (hits and guard rejections included).
  std::array<std::uint64_t, kernel::STATUS_COUNT> outcomes{};
  /// Ray steps that noticed each kernel::EVENT_* (bit e counted in events[e]).
  std::array<std::uint64_t, kernel::EVENT_COUNT> events{};
  /// Adds another extraction's counts (tiles, threads).
  void add(const ExtractStats& o);
  /// Every count under its report name: generated, candidates, projected, projections, hits,
  /// guard_rejected, then one per other outcome and per event.
  [[nodiscard]] std::vector<std::pair<std::string, std::uint64_t>> named() const;
};

/// Per-pixel result of an extraction; row 0 is the top row of the image.
struct HitImage {
  int width = 0, height = 0;
  std::vector<glm::vec4> position;  ///< xyz world mm of the hit, w = 1 where there is a hit
  std::vector<glm::vec4> normal;    ///< xyz unit normal facing the viewer, w = 0
  /// Where the method traced mirror rays (the point PSS's --reflect), each hit's reflected hit as
  /// position and normal are (w = 1 where the mirror ray met the surface; normal.w = kShadowFlag
  /// where that point lies in shadow); empty otherwise.
  std::vector<glm::vec4> reflectedPosition, reflectedNormal;
  [[nodiscard]] bool hasReflection() const { return !reflectedPosition.empty(); }
  [[nodiscard]] bool hit(int x, int y) const { return position[std::size_t(y) * width + x].w > 0.5f; }
  [[nodiscard]] std::size_t hitCount() const;
  /// An image of the camera's size without hits.
  [[nodiscard]] static HitImage empty(int width, int height);
};

/// Called with the fraction done; may be empty.
using ProgressFn = std::function<void(double)>;

/// Slices front to back per pixel ray: at each slice point in an occupied brick that passes the
/// feature threshold run pssRayStep; the first hit ends the ray (the GPU's depth test). With
/// params.fallback (iso-surfaces), a pixel left empty, or hit more than fallbackSlack behind the
/// ray's first crossing of the trilinear iso-surface, gets that crossing (core/raycast.h
/// raycastFirstHit), its normal's w set to 1.
[[nodiscard]] HitImage extractCpu(const PssVolume& vol, const PssParams& params, const Camera& camera,
                                  const BrickOccupancy& occupancy, const SlicePlan& plan, ExtractStats& stats,
                                  const ProgressFn& progress = {});

}  // namespace isopoint
