// An indexed triangle mesh in world millimetres (the mesh baseline's surface; OFF files' faces
// are not kept).
#pragma once

#include <vector>

#include <glm/glm.hpp>

namespace isopoint {

struct TriangleMesh {
  std::vector<glm::vec3> positions;  ///< world mm
  std::vector<glm::uvec3> triangles;
};

}  // namespace isopoint
