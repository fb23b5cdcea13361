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
  /// Whether the iso-value can be crossed in the brick that holds p, clamped into the volume box:
  /// its voxels' range holds the iso-value (a gradient surface: the brick is occupied). What the
  /// march asks: a brick the iso-value does not cross holds no crossing, whatever the band (a
  /// ray's entry point may lie a rounding error outside the box, yet its brick is the first the
  /// ray crosses; the GPU's brickOf clamps alike).
  [[nodiscard]] bool crossedBrickAt(const glm::dvec3& p) const;
  [[nodiscard]] std::size_t occupiedCount() const;
  [[nodiscard]] std::size_t brickCount() const { return flags_.size(); }
  /// The cube around p's brick (p inside the volume box, its brick not crossed): no brick within
  /// Chebyshev distance r - 1 of it is crossed, r its emptyDistance (returned in `reach`);
  /// the distance along the unit direction from p to where the ray leaves the cube's voxels. The
  /// march skips that far at once.
  [[nodiscard]] double emptyExitDistance(const glm::dvec3& p, const glm::dvec3& dir, int* reach = nullptr) const;
  /// Per brick (x fastest): 0 when the iso-value crosses it (crossedBrickAt), else the Chebyshev
  /// distance in bricks to the nearest crossed brick, kFarEmpty when none lies nearer than that
  /// (a volume without any: all of it). The crossed bricks are those of the band at threshold 0.
  /// One fetch gives the march its skip (uploaded as the march's brick texture).
  [[nodiscard]] const std::vector<std::uint8_t>& emptyDistances() const { return emptyDistance_; }
  static constexpr std::uint8_t kFarEmpty = 255;
  /// The flags, x fastest (for upload as a texture).
  [[nodiscard]] const std::vector<std::uint8_t>& flags() const { return flags_; }
  /// World-space box of a brick's cells.
  void brickBox(int bx, int by, int bz, glm::dvec3& lo, glm::dvec3& hi) const;

 private:
  glm::ivec3 dims_, bricks_;
  int size_;
  glm::dvec3 origin_, spacing_;
  std::vector<std::uint8_t> flags_;
  std::vector<std::uint8_t> crossing_;  // the iso-value lies in the brick's value range
  std::vector<std::uint8_t> emptyDistance_;
  void buildEmptyDistances();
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
