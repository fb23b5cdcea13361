// Per-voxel fields derived from a grid: the gradient and the feature measure that decides which
// fragments are worth projecting (paper 001, section 5.1).
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "core/grid.h"

namespace isopoint {

/// Which surface is extracted: an iso-surface f = v, or the surface of high gradient magnitude.
enum class SurfaceKind { Iso, Gradient };

/// The surface the user asked for, with the feature threshold tau in absolute units.
struct SurfaceSpec {
  SurfaceKind kind = SurfaceKind::Iso;
  double iso = 0.5;        ///< iso-value v (absolute units), for SurfaceKind::Iso
  double threshold = 0.5;  ///< Iso: fragments need |v - f| <= threshold; Gradient: |grad f|^2/max^2 >= threshold
};

/// Gradient by central differences filtered with a Sobel kernel ([-1,0,1]/(2 s) along the axis,
/// [1,2,1]/4 across it), in value units per mm; borders clamp.
[[nodiscard]] std::vector<glm::vec3> sobelGradient(const Grid& grid);

class BrickOccupancy;

/// The Sobel gradient of a grid, held for every voxel or only near the surface. An iso-surface's
/// projections, crossings and normals read the gradient within a few voxels of the cells whose
/// values meet the feature band (the occupied bricks), so the near-surface field keeps those
/// bricks and their neighbours and is zero elsewhere: at 512^3 it saves most of the 12 bytes a
/// voxel the dense field costs (issue 13's memory goal). Gradient surfaces need the dense field.
class GradientField {
 public:
  GradientField() = default;
  /// Every voxel: sobelGradient(grid).
  [[nodiscard]] static GradientField dense(const Grid& grid);
  /// The voxel bricks (8^3) that overlap an occupied cell brick of `occupancy` or one of its 26
  /// neighbours, bit-identical to sobelGradient there; zero elsewhere.
  [[nodiscard]] static GradientField nearSurface(const Grid& grid, const BrickOccupancy& occupancy);
  /// The stored gradient at a voxel (zero outside the kept bricks of a near-surface field).
  [[nodiscard]] glm::vec3 at(int i, int j, int k) const {
    if (slots_.empty()) return values_[(std::size_t(k) * dims_.y + j) * dims_.x + i];
    const std::int32_t slot = slots_[(std::size_t(k >> kShift) * bricks_.y + (j >> kShift)) * bricks_.x + (i >> kShift)];
    if (slot < 0) return glm::vec3(0.0f);
    return values_[std::size_t(slot) * kBrickVoxels + (((((k & kMask) << kShift) + (j & kMask)) << kShift) + (i & kMask))];
  }
  [[nodiscard]] bool isDense() const { return slots_.empty(); }
  /// The per-voxel array of a dense field (x fastest); empty for a near-surface one. Throws
  /// std::logic_error once released.
  [[nodiscard]] const std::vector<glm::vec3>& denseValues() const;
  /// Largest gradient magnitude over the stored voxels (0 for a constant grid). Throws
  /// std::logic_error once released.
  [[nodiscard]] double maxNorm() const;
  /// Bytes held (values and the brick table).
  [[nodiscard]] std::size_t bytes() const { return values_.size() * sizeof(glm::vec3) + slots_.size() * sizeof(std::int32_t); }
  /// Fraction of the voxels whose gradient is stored (1 for a dense field).
  [[nodiscard]] double storedFraction() const;
  /// Slices [z0, z1) of the field, x fastest, into out (zero outside the kept bricks): copied while
  /// the values are held, computed again from `grid` (the one the field was made from) by the same
  /// Sobel rows once released, bit-identical either way. The texture upload reads it this way.
  void slab(const Grid& grid, int z0, int z1, glm::vec3* out) const;
  /// Drops the stored values and keeps which bricks are stored: at() may not be called afterwards
  /// (unchecked: it is the projections' inner loop), maxNorm() and denseValues() throw, slab()
  /// works. A render whose CPU work is done (the cell fits are built) releases it before the
  /// texture upload, which is its memory peak.
  void release();
  [[nodiscard]] bool released() const { return released_; }

 private:
  static constexpr int kShift = 3, kMask = 7, kBrickVoxels = 512;
  glm::ivec3 dims_{0}, bricks_{0};
  std::vector<glm::vec3> values_;   // dense: x fastest; near-surface: one 8^3 block per kept brick
  std::vector<std::int32_t> slots_; // near-surface: block of each voxel brick, -1 when not kept
  bool released_ = false;
};

/// What the projection and the ray casts read the gradient through: a GradientField, or a plain
/// per-voxel array (x fastest) such as sobelGradient's.
class GradientView {
 public:
  GradientView() = default;  ///< empty: reads nothing until assigned
  GradientView(const std::vector<glm::vec3>& dense) : dense_(dense.data()) {}  // NOLINT: implicit by design
  GradientView(const GradientField& field) : field_(&field) {}               // NOLINT: implicit by design
  [[nodiscard]] glm::vec3 at(const Grid& grid, int i, int j, int k) const {
    return field_ ? field_->at(i, j, k) : dense_[grid.index(i, j, k)];
  }
  /// Slices [z0, z1), x fastest (GradientField::slab; a plain array is copied).
  void slab(const Grid& grid, int z0, int z1, glm::vec3* out) const;

 private:
  const glm::vec3* dense_ = nullptr;
  const GradientField* field_ = nullptr;
};

/// The volume smoothed by the 3x3x3 binomial filter ([1 2 1]/4 per axis, borders clamp): the fair
/// ray-cast competitor on noisy data (`--smooth`, any method).
/// How binomialSmooth treats the missing neighbour past a border voxel: `Clamp` repeats the border
/// value (`--smooth`), `Linear` extrapolates 2 f(0) - f(1), which leaves fields linear across the
/// border unchanged, so a surface the box cuts keeps its place there (the smoothed fits).
enum class SmoothBorder { Clamp, Linear };
[[nodiscard]] Grid binomialSmooth(const Grid& grid, SmoothBorder border = SmoothBorder::Clamp);
/// The binomial filter's variance per axis, in voxels^2 ([1 2 1]/4: (1 + 1) / 4).
inline constexpr double kBinomialVariance = 0.5;

/// Otsu's threshold of the finite values' 256-bin histogram (the value between the two classes
/// that maximises the between-class variance: air against tissue on CT); the minimum for a
/// constant grid.
[[nodiscard]] double otsuThreshold(const Grid& grid);

/// Largest gradient magnitude in the field (0 for a constant grid).
[[nodiscard]] double maxGradientNorm(const std::vector<glm::vec3>& gradient);

/// Feature measure of paper 001, section 5.1, at one point: |v - f| for an iso-surface,
/// |grad f|^2 / max |grad f|^2 for a gradient surface.
[[nodiscard]] inline double featureAt(const SurfaceSpec& surface, double value, const glm::dvec3& gradient,
                                      double maxGradient) {
  if (surface.kind == SurfaceKind::Iso) return std::abs(surface.iso - value);
  return maxGradient > 0 ? glm::dot(gradient, gradient) / (maxGradient * maxGradient) : 0.0;
}

/// True when a feature measure passes the threshold of the surface.
[[nodiscard]] inline bool featurePasses(double feature, const SurfaceSpec& surface) {
  return surface.kind == SurfaceKind::Iso ? feature <= surface.threshold : feature >= surface.threshold;
}

}  // namespace isopoint
