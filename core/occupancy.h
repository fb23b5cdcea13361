// Empty-space skipping for the slice passes: a coarse grid of bricks that says where a candidate
// fragment can pass the feature threshold, and the view-aligned slice polygons clipped to those
// bricks (paper 001, section 5.1: slices spaced b = k h, clipped to the volume).
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "core/camera.h"
#include "core/fields.h"
#include "core/grid.h"

namespace isopoint {

/// Which bricks of cells can hold a fragment whose trilinear feature passes the threshold.
class BrickOccupancy {
 public:
  /// Iso: a brick is occupied when the value range of its voxels meets [v - tau, v + tau] (a
  /// trilinear value is a convex combination of its cell's corners). Gradient: when a voxel's
  /// |grad f|^2 / max^2 reaches the threshold (|trilinear grad| <= max corner |grad|).
  BrickOccupancy(const Grid& grid, const std::vector<glm::vec3>& gradient, const SurfaceSpec& surface,
                 double maxGradient, int brickSize = 8);
  [[nodiscard]] glm::ivec3 brickDims() const { return bricks_; }
  [[nodiscard]] int brickSize() const { return size_; }
  [[nodiscard]] bool occupied(int bx, int by, int bz) const;
  /// True when the world point lies inside the volume box in an occupied brick.
  [[nodiscard]] bool occupiedAt(const glm::dvec3& p) const;
  /// Whether the brick that holds p, clamped into the volume box, is occupied: what the march
  /// asks (a ray's entry point may lie a rounding error outside the box, yet its brick is the
  /// first the ray crosses; the GPU's brickOf clamps alike).
  [[nodiscard]] bool occupiedBrickAt(const glm::dvec3& p) const;
  [[nodiscard]] std::size_t occupiedCount() const;
  [[nodiscard]] std::size_t brickCount() const { return flags_.size(); }
  /// The largest empty cell of the pyramid that holds p's brick (p inside the volume box, its
  /// brick empty): its level (0: the brick alone) and the distance along the unit direction from
  /// p to where the ray leaves it. The march skips that far at once.
  [[nodiscard]] double emptyExitDistance(const glm::dvec3& p, const glm::dvec3& dir, int* level = nullptr) const;
  /// Levels of the skip pyramid: level 0 is the bricks padded to a power of two per axis (the
  /// padding empty), level L + 1 ORs 2 x 2 x 2 cells of level L, the last is one cell.
  [[nodiscard]] int levelCount() const { return int(pyramid_.size()); }
  [[nodiscard]] glm::ivec3 levelDims(int level) const { return glm::max(padded_ >> level, glm::ivec3(1)); }
  /// The flags of one level, x fastest (for upload as a mip level).
  [[nodiscard]] const std::vector<std::uint8_t>& level(int level) const { return pyramid_[std::size_t(level)]; }
  /// The flags, x fastest (for upload as a texture).
  [[nodiscard]] const std::vector<std::uint8_t>& flags() const { return flags_; }
  /// World-space box of a brick's cells.
  void brickBox(int bx, int by, int bz, glm::dvec3& lo, glm::dvec3& hi) const;

 private:
  glm::ivec3 dims_, bricks_;
  int size_;
  glm::dvec3 origin_, spacing_;
  std::vector<std::uint8_t> flags_;
  glm::ivec3 padded_{1};
  std::vector<std::vector<std::uint8_t>> pyramid_;
  void buildPyramid();
};

/// View-aligned planes d_k = first + k spacing (eye-space depth along the view direction), front
/// to back, covering a box.
struct SlicePlan {
  glm::dvec3 eye{0.0}, forward{0, 0, 1};
  double first = 0.0;
  double spacing = 1.0;
  int count = 0;
  /// Eye-space depth of slice k.
  [[nodiscard]] double depth(int k) const { return first + k * spacing; }
};

/// Slices spaced b across the grid's box as seen by the camera.
[[nodiscard]] SlicePlan makeSlicePlan(const Camera& camera, const Grid& grid, double b);

/// Triangles (world positions, three per triangle) of every slice clipped to every occupied
/// brick, ordered front to back by slice.
[[nodiscard]] std::vector<glm::vec3> sliceTriangles(const SlicePlan& plan, const BrickOccupancy& occupancy);

}  // namespace isopoint
