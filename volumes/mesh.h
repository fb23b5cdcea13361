// The mesh baseline's extraction: OpenVDB's volumeToMesh (marching-cubes family with adaptive
// polygons, run here with adaptivity 0) at an iso-value, in world millimetres.
#pragma once

#include "core/grid.h"
#include "core/triangle_mesh.h"

namespace isopoint {

/// The iso-surface of the grid as triangles (quads split in two).
[[nodiscard]] TriangleMesh extractIsoMesh(const Grid& grid, double iso);

}  // namespace isopoint
