// The mesh baseline's extraction: OpenVDB's volumeToMesh (marching-cubes family with adaptive
// polygons, run here with adaptivity 0) at an iso-value, in world millimetres.
#pragma once

#include <vector>

#include <glm/glm.hpp>

#include "core/grid.h"

namespace isopoint {

struct TriangleMesh {
  std::vector<glm::vec3> positions;  ///< world mm
  std::vector<glm::uvec3> triangles;
};

/// The iso-surface of the grid as triangles (quads split in two).
[[nodiscard]] TriangleMesh extractIsoMesh(const Grid& grid, double iso);

}  // namespace isopoint
