// Colour by value: each hit's base colour from a volume's value there, through a colour map, or
// from a label volume's label through a palette. The sampled volume may be the rendered one or a
// second volume placed in the same world (patient) space.
#pragma once

#include <optional>
#include <vector>

#include <glm/glm.hpp>

#include "core/camera.h"
#include "core/colour_maps.h"
#include "core/grid.h"
#include "core/patient_space.h"
#include "core/ray_extract.h"

namespace isopoint {

struct ValueColouring {
  enum class Mode { Value, Labels };
  Mode mode = Mode::Value;
  const Grid* volume = nullptr;  ///< the volume sampled, in its own scene axes
  /// World placement of the hits' scene axes and of the sampled volume's; both empty when the
  /// volume sampled is the one rendered (or neither is in patient space: scene axes are shared).
  std::optional<PatientFrame> hitsToWorld, volumeToWorld;
  glm::dvec2 range{0.0, 1.0};  ///< values mapped to the map's ends (Value)
  ColourMapName map = ColourMapName::Viridis;
  const LabelPalette* palette = nullptr;  ///< Labels; null: the default palette
  double depth = 0;  ///< mm behind the hit along the ray where the value is taken (0: at the hit)
};

/// The sampled volume's value behind every hit (Value: trilinear; Labels: labelAt), NaN for
/// pixels without a hit or whose point lies outside the volume.
[[nodiscard]] std::vector<double> hitValues(const HitImage& hits, const Camera& camera, const ValueColouring& colouring);

/// The range a value map spans when none is given: the 2nd and 98th percentiles of the finite
/// values (what the image shows, robust to a few outliers); {0, 1} when there are none.
[[nodiscard]] glm::dvec2 robustRange(const std::vector<double>& values);

/// The value colouring's base colour for every hit (`fallback` where the point lies outside the
/// sampled volume, or on label 0); `fallback` for pixels without a hit.
[[nodiscard]] std::vector<glm::vec3> valueBaseColours(const HitImage& hits, const Camera& camera, const ValueColouring& colouring,
                                                      const glm::vec3& fallback);

/// The label at a scene position of a label volume: the most frequent non-zero rounded value among
/// the 8 voxels around it (so a surface between a label and the background takes the label), or,
/// where all 8 are 0, among the 64 of the 4^3 block around them (a fitted surface may stand a
/// fraction of a voxel outside the label's own voxels: a binary label's edge lies anywhere between
/// two of them); 0 when those are all 0 or the point lies outside the grid.
[[nodiscard]] std::int64_t labelAt(const Grid& labels, const glm::dvec3& p);

}  // namespace isopoint
