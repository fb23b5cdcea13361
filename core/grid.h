// A scalar volume on a regular grid: the one type every stage of isopoint passes along.
#pragma once

#include <algorithm>
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace isopoint {

class Shape;

/// A regular 3D grid of float samples; voxel (i,j,k) sits at origin + (i,j,k) * spacing (mm).
struct Grid {
  glm::ivec3 dims{0};
  glm::dvec3 spacing{1.0};
  glm::dvec3 origin{0.0};
  /// Columns: unit world directions of the index axes (the file's orientation, kept so `convert`
  /// can write it back). Rendering uses index order with the physical spacing and ignores it.
  glm::dmat3 directions{1.0};
  /// "RAS" when origin and directions are patient coordinates (NIfTI's convention; LPS inputs are
  /// converted), "" when the input names no space.
  std::string space;
  std::vector<float> values;  ///< x fastest, then y, then z
  /// Analytic ground truth, set for synthetic inputs only.
  std::shared_ptr<const Shape> truth;
  /// The range the data are meant to span (synthetic: [0,1] before noise; files: finite min/max).
  /// kappa and tau are given as fractions of it (README "Parameters").
  double nominalMin = 0.0;
  double nominalMax = 1.0;
  /// The iso-value a format or generator suggests (synthetic truth, VDB level set 0); empty
  /// when the caller should choose (README "Default iso-value").
  std::optional<double> suggestedIso;

  [[nodiscard]] std::size_t voxelCount() const {
    return std::size_t(dims.x) * std::size_t(dims.y) * std::size_t(dims.z);
  }
  [[nodiscard]] std::size_t index(int i, int j, int k) const {
    return (std::size_t(k) * std::size_t(dims.y) + std::size_t(j)) * std::size_t(dims.x) + std::size_t(i);
  }
  [[nodiscard]] float at(int i, int j, int k) const { return values[index(i, j, k)]; }
  /// Value at a voxel index clamped into the grid (border voxels repeat, as GL's CLAMP_TO_EDGE).
  [[nodiscard]] float atClamped(int i, int j, int k) const;
  /// World position (mm) of a voxel index (may be fractional).
  [[nodiscard]] glm::dvec3 world(const glm::dvec3& idx) const { return origin + idx * spacing; }
  /// Fractional voxel index of a world position.
  [[nodiscard]] glm::dvec3 toIndex(const glm::dvec3& p) const { return (p - origin) / spacing; }
  /// World-space corners of the box spanned by the voxel centres.
  [[nodiscard]] glm::dvec3 boxMin() const { return origin; }
  [[nodiscard]] glm::dvec3 boxMax() const { return origin + glm::dvec3(dims - 1) * spacing; }
  [[nodiscard]] double minSpacing() const { return std::min(spacing.x, std::min(spacing.y, spacing.z)); }
  [[nodiscard]] double nominalRange() const { return nominalMax - nominalMin; }
  /// Trilinear value at a world position (clamped at the border).
  [[nodiscard]] double trilinear(const glm::dvec3& p) const;
};

/// Finite minimum and maximum of the values (NaN and Inf are skipped); {0,0} when none is finite.
[[nodiscard]] std::pair<double, double> finiteRange(const std::vector<float>& values);

/// Throws std::invalid_argument unless dims are positive, spacing positive and finite, and the
/// value count matches dims.
void validateGrid(const Grid& grid);

/// Replaces NaN and Inf voxels by the nearest finite bound (so fields and fits stay finite);
/// returns how many were replaced.
std::size_t sanitizeNonFinite(Grid& grid);

/// Trilinear interpolation weights and base index of a fractional index, clamped into the grid.
template <class Fetch>
double trilinearAt(const glm::ivec3& dims, const glm::dvec3& idx, Fetch&& fetch) {
  glm::dvec3 c = glm::clamp(idx, glm::dvec3(0.0), glm::dvec3(dims - 1));
  glm::ivec3 i0 = glm::min(glm::ivec3(glm::floor(c)), glm::max(dims - 2, glm::ivec3(0)));
  glm::dvec3 f = c - glm::dvec3(i0);
  glm::ivec3 i1 = glm::min(i0 + 1, dims - 1);
  double v = 0.0;
  for (int dz = 0; dz < 2; ++dz)
    for (int dy = 0; dy < 2; ++dy)
      for (int dx = 0; dx < 2; ++dx) {
        double w = (dx ? f.x : 1 - f.x) * (dy ? f.y : 1 - f.y) * (dz ? f.z : 1 - f.z);
        if (w == 0.0) continue;
        v += w * fetch(dx ? i1.x : i0.x, dy ? i1.y : i0.y, dz ? i1.z : i0.z);
      }
  return v;
}

}  // namespace isopoint
