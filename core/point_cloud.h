// A cloud of surface samples: what point files (PLY, XYZ/PWN, OFF) and `synthetic-points:` specs
// become, and what the point methods (splats now, the point PSS of paper 001 section 5.2 and SLIM
// later) render.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace isopoint {

class Shape;

/// An axis-aligned box in world mm; empty when lo > hi.
struct Bounds {
  glm::dvec3 lo{1.0}, hi{-1.0};
  [[nodiscard]] bool empty() const { return lo.x > hi.x || lo.y > hi.y || lo.z > hi.z; }
  [[nodiscard]] glm::dvec3 centre() const { return 0.5 * (lo + hi); }
  /// Grows the box to hold p.
  void add(const glm::dvec3& p);
};

/// Points in world mm with optional unit normals and an optional scalar per point.
struct PointCloud {
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;  ///< empty, or one unit normal per position
  std::vector<float> values;       ///< empty, or one value per position
  std::string valueName;           ///< the file's name for `values` (PLY "intensity", "confidence", ...)
  /// The analytic surface the points were sampled from (synthetic-points: specs only).
  std::shared_ptr<const Shape> truth;

  [[nodiscard]] std::size_t size() const { return positions.size(); }
  [[nodiscard]] bool hasNormals() const { return !normals.empty(); }
  [[nodiscard]] bool hasValues() const { return !values.empty(); }
  /// The bounding box of the positions (what the camera frames).
  [[nodiscard]] Bounds bounds() const;
  /// Bytes held per point: position, plus normal and value where present.
  [[nodiscard]] double bytesPerPoint() const;
};

/// Throws std::invalid_argument unless every position is finite, normals and values are empty or
/// one per point, and every normal is finite and of unit length within 1e-3.
void validatePointCloud(const PointCloud& cloud);

/// The cloud's average spacing as CGAL defines it: each point's mean distance to its k nearest
/// other points, averaged over the points (estimated on an even sample of at most `samples` of
/// them, exactly for each, holding about 50 bytes a sampled point and none a cloud point: a k-d
/// tree over a subsample bounds each sample's neighbours, one pass over the cloud finds them);
/// 0 for fewer than two points. The
/// natural unit of a splat radius and of a smoothing length: nearest-neighbour distances alone
/// understate the gaps of randomly placed points.
[[nodiscard]] double meanPointSpacing(const PointCloud& cloud, int k = 6, std::size_t samples = 2000);

/// The points kept when no two may lie closer than `spacing` (mm): each point in order is kept
/// unless a kept one lies within `spacing`, so every dropped point has a kept one within
/// `spacing`. Normals and values follow their points; spacing <= 0 keeps all.
[[nodiscard]] PointCloud thinPoints(const PointCloud& cloud, double spacing);

}  // namespace isopoint
