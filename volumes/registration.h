// Registered range scans: a Stanford `.conf` file (the bunny's bun.conf) gives the rigid transform
// of each scan into one frame, `bmesh FILE tx ty tz qx qy qz qw` (translation, then a unit
// quaternion, x y z w, whose conjugate turns the scan into the frame), so several scans merge into
// one cloud (`slim build --registration`).
// The parser refuses hostile files as the other readers do: bounded size and line count, finite
// numbers, a non-zero quaternion, no duplicate file.
#pragma once

#include <cstddef>
#include <map>
#include <string>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include "core/point_cloud.h"

namespace isopoint {

/// p -> rotation p + translation.
struct RigidTransform {
  glm::dvec3 translation{0.0};
  glm::dquat rotation{1.0, 0.0, 0.0, 0.0};
};

/// The scans' transforms by file name (the name as written, without folders). `camera` and other
/// lines are skipped; a malformed `bmesh` line, a non-finite number, a zero quaternion or a file
/// named twice throws VolumeError naming `name`, the line and the reason.
[[nodiscard]] std::map<std::string, RigidTransform> parseRegistration(const std::string& text, const std::string& name);
/// Reads and parses a `.conf` file (a regular file of at most 1 MiB).
[[nodiscard]] std::map<std::string, RigidTransform> loadRegistration(const std::string& path);
/// Moves the points (and turns their normals) by the transform.
void applyTransform(PointCloud& cloud, const RigidTransform& transform);

}  // namespace isopoint
