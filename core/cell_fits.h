// The cell scheme of the PSS (not in paper 001; README "The cell scheme"): the PSS fit of every
// cell the iso-surface crosses, computed once in double on the CPU (the fits do not depend on the
// view), stored sparsely, and drawn as the zero set of their blend
// (share/shaders/kernel/cell_surface.glsl) found from each ray's first trilinear crossing. The
// GPU draws it with gpu/pss_cell_method; extractCellsCpu is its double-precision twin.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "core/camera.h"
#include "core/occupancy.h"
#include "core/pss.h"
#include "core/ray_extract.h"

namespace isopoint {

/// The fits of the surface-crossing cells (cell c spans voxels c .. c + 1 on every axis), in
/// bricks of kernel::CELL_BRICK^3 cells: a brick without fits costs one index.
struct CellFitTable {
  glm::ivec3 cells{0};   ///< cells per axis: the grid's dims - 1
  glm::ivec3 bricks{0};  ///< bricks per axis
  std::vector<std::int32_t> brickBase;  ///< per brick (x fastest): its first slot, or -1
  std::vector<std::int32_t> slots;      ///< CELL_BRICK^3 per brick with fits (x fastest): fit index, or -1
  /// Three per fit, the polynomial's frame origin moved onto the surface (D = 0):
  /// (q, A), (n, B), (u, C); the frame's w is n x u (kernel/fits.glsl tangentFrame).
  std::vector<glm::vec4> fits;
  std::uint64_t crossingCells = 0;  ///< cells with corners on both sides of the iso-value (a gradient surface: a corner passing its threshold)
  std::uint64_t fitted = 0;         ///< of those, whose projection hit near the cell
  std::uint64_t projectedAway = 0;  ///< projections that landed further than kMaxCellProjection from the cell
  /// Projections of the crossing cells by outcome (kernel::STATUS_*).
  std::array<std::uint64_t, kernel::STATUS_COUNT> outcomes{};
  std::array<std::uint64_t, kernel::EVENT_COUNT> events{};

  /// Bytes the table holds.
  [[nodiscard]] std::size_t bytes() const;
  /// The fit of a cell (false outside the grid or without one), as kernel/cell_surface.glsl reads it.
  [[nodiscard]] bool fitAt(const glm::ivec3& cell, LocalPolynomial& poly) const;
};

/// A cell's projection is kept when it lands within this many cells (per axis) of the cell's centre.
inline constexpr double kMaxCellProjection = 1.5;

/// Whether a volume's PSS is drawn by the cell scheme: params.scheme asks for it and the surface is
/// an iso-surface of a volume with a gradient (a gradient surface has no trilinear crossing to
/// start from: it keeps the slice passes).
[[nodiscard]] bool cellSchemeApplies(const PssParams& params, const PssVolume& volume);

/// How far a low-pass filter of per-axis variance `variance` (mm^2) moved the iso-surface that
/// `poly` fits, along poly.n (mm): a step profile symmetric about the iso (f'' = 0 there) under
/// the filter obeys df/dt = 1/2 tr(Sigma Hess f), so its level set moves along n by
/// 1/2 tr(S_T Hess h) = A u'Su + B w'Sw + C u'Sw, with Hess h = [[2A, C], [C, 2B]] the height's
/// Hessian in the frame (u, w) and S = diag(variance): towards the centre of curvature
/// (mean curvature flow; a sphere of radius R under variance s^2 shrinks by s^2 / R). Bounded by
/// kMaxPrefilterShift of the finest spacing, where the first-order rule stops holding (a structure
/// about as thin as the filter).
[[nodiscard]] double prefilterShrink(const LocalPolynomial& poly, const glm::dvec3& variance);
/// The largest shrink prefilterShrink corrects, in the finest spacing.
inline constexpr double kMaxPrefilterShift = 0.25;

/// Projects the centre of every cell the iso-surface crosses (pssProject with params), in parallel;
/// progress gets the fraction done. For a gradient surface (what `extract --gradient` samples; the
/// renderer keeps the slice passes for those) the cells with a corner whose feature passes the
/// threshold are projected. Where volume.prefilterVariance is non-zero each fit is moved back by
/// the shrink the filter caused (prefilterShrink), so the blend stands where the unfiltered surface
/// does while its noise is the filtered volume's.
[[nodiscard]] CellFitTable buildCellFits(const PssVolume& volume, const PssParams& params, const ProgressFn& progress = {});

/// The zero of the fits' blend on the ray nearest its trilinear crossing at ray parameter tSeed,
/// with the blended unit normal facing the ray (kernel/cell_surface.glsl cellSurfaceHit in double).
[[nodiscard]] bool cellRayHit(const Grid& grid, const CellFitTable& table, const PssConstants& c, const Ray& ray, double tSeed,
                              glm::dvec3& hit, glm::dvec3& normal);
/// The same, with its outcome: kernel::CELL_HIT, CELL_NO_FITS (no fit covers the crossing) or CELL_FAILED.
[[nodiscard]] int cellRayOutcome(const Grid& grid, const CellFitTable& table, const PssConstants& c, const Ray& ray,
                                 double tSeed, glm::dvec3& hit, glm::dvec3& normal);
/// Where a ray has no trilinear crossing: the blend's zero from the march's sample nearest the
/// iso-value (ray parameter tClosest, `across` = |f - iso| / |grad f| there in mm), kept only where
/// F changes sign across it (kernel/cell_surface.glsl cellSilhouetteHit).
[[nodiscard]] int cellSilhouetteOutcome(const Grid& grid, const CellFitTable& table, const PssConstants& c, const Ray& ray,
                                        double tClosest, double across, glm::dvec3& hit, glm::dvec3& normal);

/// Pixel counts of one cell-scheme extraction.
struct CellExtractStats {
  std::uint64_t seeded = 0;    ///< rays that met a trilinear crossing
  std::uint64_t blended = 0;   ///< of those, hit on the blend of the fits
  std::uint64_t fallback = 0;  ///< of those, given the trilinear crossing instead
};

/// Every pixel: the first trilinear crossing (core/raycast.h raycastFirstHit), then the zero of
/// the fits' blend along the ray near it, or, while no fit covers a crossing, near the next one (up
/// to kernel::CELL_SEED_ATTEMPTS); where none holds and params.fallback, the first crossing with its
/// normal's w set to 1.
[[nodiscard]] HitImage extractCellsCpu(const PssVolume& volume, const PssParams& params, const CellFitTable& table,
                                       const Camera& camera, const BrickOccupancy& occupancy, CellExtractStats& stats);

/// Newton's stopping step and the largest shift across the surface from the trilinear crossing
/// (mm; the kernel's uCellTolerance and uCellMaxShift).
[[nodiscard]] double cellTolerance(const PssConstants& c);
[[nodiscard]] double cellMaxShift(const PssConstants& c);

}  // namespace isopoint
