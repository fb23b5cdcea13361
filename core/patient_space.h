// Patient space: a volume's voxels placed by its direction matrix, spacing and origin (RAS mm).
// The methods draw in the grid's own axes (origin + index * spacing); the camera is turned into
// those axes instead, and what leaves the renderer (EXR positions, the report) is turned back.
#pragma once

#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/grid.h"

namespace isopoint {

/// p_patient = rotation * p_scene + offset, for the scene's axes (Grid::world) after
/// placeInPatientSpace; rotation is proper (det +1).
struct PatientFrame {
  glm::dmat3 rotation{1.0};
  glm::dvec3 offset{0.0};
  [[nodiscard]] glm::dvec3 point(const glm::dvec3& p) const { return rotation * p + offset; }
  [[nodiscard]] glm::dvec3 direction(const glm::dvec3& d) const { return rotation * d; }
  /// The scene position of a patient position.
  [[nodiscard]] glm::dvec3 toScene(const glm::dvec3& p) const { return glm::transpose(rotation) * (p - offset); }
};

/// What placing a grid did, for the report's notes.
struct PatientPlacement {
  PatientFrame frame;
  bool mirrored = false;   ///< the directions were left-handed: the x axis's voxels were reversed
  double shearDeg = 0;     ///< largest departure of an axis pair from 90 degrees (0: orthogonal)
};

/// Makes the grid's frame a rotation: a left-handed direction matrix (det < 0) has its x voxels
/// reversed in place (the same anatomy, now right-handed); directions that are not orthogonal are
/// replaced by their Gram-Schmidt rotation (positions then agree at the origin and along x only;
/// the shear is reported). Throws std::invalid_argument for degenerate directions.
[[nodiscard]] PatientPlacement placeInPatientSpace(Grid& grid);

/// Directions from an orientation code: the letter each index axis points to ("LPI": i towards the
/// patient's left, j posterior, k inferior; the DICOM / ITK convention). Throws
/// std::invalid_argument unless it has three letters of R/L, A/P, S/I, one of each pair.
[[nodiscard]] glm::dmat3 directionsFromCode(const std::string& code);

}  // namespace isopoint
