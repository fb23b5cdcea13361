// The point set surface of a point cloud, ray traced (paper 001, section 5.2): the CPU reference
// in double precision of share/shaders/kernel/point_pss.glsl (the same source the GPU pass
// compiles) and the uniform grid both range-query through.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "core/camera.h"
#include "core/kernel_constants.h"
#include "core/point_cloud.h"
#include "core/ray_extract.h"

namespace isopoint {

/// The PSS's lengths for one cloud.
struct PointPssParams {
  double h = 0;           ///< smoothing length (mm): Gaussian weights exp(-d^2/h^2), range query 2h
  double ballRadius = 0;  ///< b (mm): how far from its point a quadric is trusted
  int iterations = 2;     ///< projections per ray (the paper's 2-3)
};

/// h = hSpacings mean point spacings (core/point_cloud.h meanPointSpacing), b = h; throws
/// std::invalid_argument when the cloud has no spacing (fewer than two distinct points).
[[nodiscard]] PointPssParams pointPssParams(const PointCloud& cloud, double hSpacings, int iterations);

/// A uniform grid of cells of side `cell` over the cloud: the points sorted by cell with each
/// cell's range (the range query), and for each cell the points whose ball of radius b touches it
/// (the first intersection). What the GPU pass uploads as storage buffers.
struct PointGrid {
  glm::dvec3 origin{0.0};
  double cell = 1.0;
  glm::ivec3 dims{0};
  std::vector<glm::vec4> points;         ///< xyz sorted by cell, w unused
  std::vector<std::uint32_t> original;   ///< the input index of each sorted point
  std::vector<std::int32_t> cellStart;   ///< per cell (x fastest) its first point, then the end
  std::vector<std::int32_t> ballStart;   ///< per cell its first entry in balls, then the end
  /// Per entry the point (xyz) and its sorted index (w, the int32's bits): a cell's entries are
  /// read in sequence, where loading each point by its index missed the cache on every entry.
  std::vector<glm::vec4> balls;
  /// Per cell: 0 when its ball list holds an entry, else the Chebyshev distance in cells to the
  /// nearest cell whose list does (kFarCells when none is nearer). No cell within reach - 1 of an
  /// empty one lists a ball, so the first intersection's walk crosses that cube in one step.
  std::vector<std::int32_t> ballReach;
  static constexpr std::int32_t kFarCells = 1 << 20;

  [[nodiscard]] std::size_t cellCount() const { return std::size_t(dims.x) * dims.y * dims.z; }
  [[nodiscard]] std::size_t bytes() const;
};

/// The sorted point index a ball entry carries in its w (the int32's bits).
[[nodiscard]] int ballSlot(const glm::vec4& entry);

/// The most cells a grid takes (the cell grows past its nominal size beyond that).
inline constexpr std::size_t kMaxPointGridCells = std::size_t(1) << 22;

/// The grid of cells of side >= cell (grown to keep within kMaxPointGridCells) with balls of
/// radius ballRadius; throws std::invalid_argument for an empty cloud or lengths that are not positive.
[[nodiscard]] PointGrid buildPointGrid(const PointCloud& cloud, double cell, double ballRadius);

/// The cloud made ready to trace: its grid and each point's initial quadric (step 1 of the paper's
/// pipeline, kernel/point_pss.glsl), three vec4 per sorted point as the cell fits store theirs:
/// (q, A), (n, B), (u, C) with the frame moved onto the quadric (D = 0); n = 0 where no fit.
struct PointPssModel {
  PointPssParams params;
  PointGrid grid;
  std::vector<glm::vec4> fits;
  std::size_t fitted = 0, unfitted = 0;  ///< points with and without an initial quadric

  [[nodiscard]] std::size_t bytes() const { return grid.bytes() + fits.size() * sizeof(glm::vec4); }
};

/// Builds the grid (cells of side 2h) and the initial quadrics in parallel.
[[nodiscard]] PointPssModel buildPointPss(const PointCloud& cloud, const PointPssParams& params, const ProgressFn& progress = {});

/// The PSS hit of one ray: its outcome kernel::POINT_* (all but MISSED and BUDGET draw), the hit and the
/// unit normal facing the ray.
[[nodiscard]] int pointRayOutcome(const PointPssModel& model, const Ray& ray, glm::dvec3& hit, glm::dvec3& normal);

/// Step 2's nearest ball alone (kernel/point_pss.glsl pointNearestPlane): the first t where the
/// ray meets a point's tangent plane inside that point's ball, and the point's input index; false
/// when it meets none.
[[nodiscard]] bool pointNearestPlaneHit(const PointPssModel& model, const Ray& ray, double& t, std::size_t& point);

/// The rays of a frame by outcome.
struct PointPssStats {
  std::array<std::uint64_t, kernel::POINT_STATUS_COUNT> outcomes{};
  std::uint64_t shadowed = 0;   ///< hits in shadow (with a light)
  std::uint64_t reflected = 0;  ///< hits whose mirror ray met the surface (with reflect)
};

/// Every pixel's ray (parallel over rows). With a light direction (unit, towards a directional
/// light; zero: none) every hit also traces its shadow ray, and a hit in shadow gets normal.w = -1
/// (kShadowFlag, what the shading pass reads). With reflect every hit also traces its mirror ray
/// (pointMirrorHit), and the image holds the reflected hits (HitImage::reflectedPosition), each
/// with its own shadow ray when there is a light.
[[nodiscard]] HitImage renderPointPssCpu(const PointPssModel& model, const Camera& camera, PointPssStats& stats,
                                         const ProgressFn& progress = {}, const glm::dvec3& shadowLight = glm::dvec3(0.0),
                                         bool reflect = false);

/// One mirror bounce: where the ray from a hit (unit normal n facing the ray) along the incoming
/// unit direction d reflected about n meets the surface again, with the normal there facing it.
[[nodiscard]] bool pointMirrorHit(const PointPssModel& model, const glm::dvec3& hit, const glm::dvec3& n, const glm::dvec3& d,
                                  glm::dvec3& reflected, glm::dvec3& reflectedNormal);

/// Whether the surface lies between a hit (unit normal n) and a directional light l.
[[nodiscard]] bool pointInShadow(const PointPssModel& model, const glm::dvec3& hit, const glm::dvec3& n, const glm::dvec3& l);

}  // namespace isopoint
