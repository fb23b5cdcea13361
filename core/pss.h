// The point-set-surface projection of paper 001 (sections 4 and 5.1) in double precision: the CPU
// reference and oracle for the GPU. Both run one source, share/shaders/kernel/pss_lattice.glsl
// (compiled as C++ here through core/kernel_dialect.h); this header is its C++ face.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "core/fields.h"
#include "core/grid.h"
#include "core/kernel_constants.h"
#include "core/solvers.h"

namespace isopoint {

/// Bound on the iterations of each Brent minimisation of eq. 4 (the GLSL twin uses the same);
/// one minimisation evaluates the energy at most kBrentIterations + 1 times.
inline constexpr int kBrentIterations = kernel::BRENT_MAX_ITERATIONS;

/// Which projection runs per fragment.
enum class PssMethod { Predictor, PredictorCorrector };

/// Which voxels a fit sees: the paper's (2 radius + 1)^3 box around the nearest voxel, or a
/// smooth spherical window of radius (radius + 1/2) voxels (not in the paper; README).
enum class NeighbourWindow { Box, Smooth };

/// What the fits see of a voxel: its centre (paper 001), its first-order projection onto the
/// iso-surface, or the iso-crossings of its edges that face the current normal (the last two not
/// in the paper; README).
enum class FitPoints { Centres, Projected, Crossings };

/// The --fit-points spelling: "centres", "projected", "crossings".
const char* fitPointsName(FitPoints f);

/// How the frame finds the surface: the paper's view-aligned slice passes, or the cell scheme
/// (not in the paper, the default on iso-surfaces: core/cell_fits.h).
enum class PssScheme { Cells, Slices };

/// Parameters of the projection; lengths are in units of the spacing lengthUnit names (the largest
/// by default), kappa and tau are fractions of the grid's nominal value range (README "Parameters").
struct PssParams {
  PssMethod method = PssMethod::PredictorCorrector;
  PssScheme scheme = PssScheme::Cells;
  int correctorIterations = 1;   ///< outer corrector passes
  double h = 1.0;                ///< smoothing length of g3 (voxels); 1.5 wins on thick smooth surfaces only (README)
  double k = 0.75;               ///< slice spacing b = k h
  double epsilon = 0.05;         ///< acceptance ||q - r|| <= epsilon (voxels)
  double kappa = 0.03;           ///< g1 = exp(-(v - f)^2 / (kappa range^2))
  double tau = 0.35;             ///< iso threshold |v - f| <= tau range
  double a1 = 0.7;               ///< corrector weight Q = a1 g + (1 - a1) g3
  int radius = 2;                ///< neighbourhood (2 radius + 1)^3 voxels around q
  NeighbourWindow window = NeighbourWindow::Smooth;
  FitPoints fitPoints = FitPoints::Crossings;
  /// Crossings: an interpolation error off a coarse axis this large (in units of the smallest
  /// spacing) halves a crossing's weight; 0 weighs them alike (README "Anisotropic voxels").
  double crossingError = 0.03;
  /// Crossings: 1 by linear interpolation along the edge, 2 by the quadratic through the four
  /// values along its line where they rise throughout, 3 by a blurred step fitted to them where one
  /// fits, else as 2; 4 by the blurred step where it fits, else the Lanczos-3 interpolant of the
  /// six values along the line (README "Beyond the paper"). 0: 4 for the cell scheme, which tables
  /// each crossing once, and 3 for the slice passes, whose fragments compute every one
  /// (resolvedCrossingOrder).
  int crossingOrder = 0;
  int predictorIterations = 4;   ///< bound on the t / normal iteration of the predictor
  int correctorInnerIterations = 4;
  int reintersections = 4;       ///< bound on restarts from a ray-polynomial intersection
  bool polish = false;           ///< after acceptance, move to the ray-polynomial hit and fit again (not in the paper)
  double band = 2.0;             ///< candidates need |v - f| / |grad f| <= band (voxels; 0: off, the paper)
  double guard = 0.5;            ///< hit consistency: |f(r) - v| / |grad f(r)| <= guard (voxels)
  /// Iso-surfaces: a pixel the projection leaves empty, or hits further than max(b, 1 voxel)
  /// behind the ray's first crossing of the trilinear iso-surface, gets that crossing (not in
  /// the paper; core/ray_extract.h).
  bool fallback = true;
  /// The cell scheme's hits take the trilinear Sobel gradient there as their normal (the ray
  /// caster's normal at the PSS's point) instead of the normal of the fits' blend: chosen by
  /// render (--normals, auto: clean anisotropic voxels, where the fits' normals lose; README).
  bool gradientNormals = false;
  /// The cell scheme: a ray with no trilinear crossing may still meet the fits' surface beside its
  /// sample nearest the iso-value (kernel/cell_surface.glsl cellSilhouetteHit); chosen by render
  /// (--silhouette, auto: voxels of 2 : 1 or more, where the trilinear silhouette falls short).
  bool fitSilhouettes = false;
  /// What a "voxel" of the lengths above is on an anisotropic grid: the smallest, the geometric
  /// mean or the largest spacing (the default: README "Anisotropic voxels").
  enum class LengthUnit { MinSpacing, MeanSpacing, MaxSpacing } lengthUnit = LengthUnit::MaxSpacing;
};

struct EdgeCrossingTable;

/// Everything the projection reads: the grid, its Sobel gradient and the surface wanted.
struct PssVolume {
  const Grid& grid;
  GradientView gradient;
  double maxGradient;
  SurfaceSpec surface;
  /// Per-axis variance (mm^2) of the low-pass filter the grid went through before the fits, zero
  /// when none: the cell fits correct the iso-surface's shrink by it (core/cell_fits.h).
  glm::dvec3 prefilterVariance{0.0};
  /// Set by a caller that reads none of grid.values once a GL method is made from this volume
  /// (`render`'s one method): the texture upload gives the values' pages back to the kernel as it
  /// passes them (they read as zeros after), and the caller empties the vector.
  bool uploadGivesBackValues = false;
  /// The crossings of the edges in some bricks, computed once (tabulateEdgeCrossings): the CPU
  /// kernel reads them there instead of computing them again in every fit whose window holds them.
  const EdgeCrossingTable* edgeCrossings = nullptr;
};

/// The crossing parameter t of every iso-crossing lattice edge that starts at a voxel of the tabled
/// bricks (8^3 voxels), as the kernel computes it (pss_lattice.glsl edgeCrossingParameter). A cell
/// fit's window holds about 60 crossing edges, each met again by the 5^3 fits around it and by
/// each of their gathers: the blurred-step crossing (kernel/crossings.glsl) made once an edge
/// instead of a few hundred times a build.
struct EdgeCrossingTable {
  static constexpr int kBrick = 8;
  glm::ivec3 dims{0}, bricks{0};
  std::vector<std::int32_t> brickBase;  ///< per brick: its first entry in t, -1 where not tabled
  std::vector<float> t;                 ///< per tabled brick, (((z * 8 + y) * 8 + x) * 3 + axis); -1 where the edge does not cross
  /// t of the edge from v along axis, or -1 where the table does not hold it.
  [[nodiscard]] double at(glm::ivec3 v, int axis) const {
    const glm::ivec3 b = v / kBrick, l = v % kBrick;
    const std::int32_t base = brickBase[(std::size_t(b.z) * bricks.y + b.y) * bricks.x + b.x];
    return base < 0 ? -1.0 : double(t[std::size_t(base) + std::size_t(((l.z * kBrick + l.y) * kBrick + l.x) * 3 + axis)]);
  }
};

/// Tabulates the edge crossings of the bricks `wanted` flags (one flag per 8^3 brick of the grid,
/// x fastest), in parallel.
[[nodiscard]] EdgeCrossingTable tabulateEdgeCrossings(const PssVolume& volume, const PssParams& params,
                                                      const std::vector<char>& wanted);

/// Whether the renderer's trilinear fallback runs: on iso-surfaces of a volume that has a gradient
/// somewhere (a plateau exactly at the iso-value holds no surface, though the ray caster's sign
/// test would show its box).
inline bool pssFallbackApplies(const PssParams& p, const PssVolume& v) {
  return p.fallback && v.surface.kind == SurfaceKind::Iso && v.maxGradient > 0.0;
}

/// The crossing order a PssParams asks for: its own where given (1..4), else 4 for the cell scheme
/// and 3 for the slice passes (on llvmpipe the Lanczos roots double the slice passes' time).
[[nodiscard]] int resolvedCrossingOrder(const PssParams& params);

/// Absolute (mm, value-unit) constants derived once from PssParams and the grid.
struct PssConstants {
  double h, b, epsilon, kappa, guard, band, a1, a2;
  int radius;
  double lengthUnit;    ///< mm: what the lengths in PssParams are multiples of
  glm::dvec3 windowAxes;  ///< the smooth window's semi-axes (mm); 0 for the box
  glm::ivec3 boxHalf;   ///< the box's half widths in voxels per axis
  int neighbourRadius;  ///< the window's half extent along the finest axis, in voxels (1..PSS_MAX_RADIUS): sizes the neighbour arrays
  bool projectVoxels;
  double fallbackSlack; ///< mm along the ray: a slice hit this far behind the first crossing is replaced
  bool fitCrossings;    ///< iso-surfaces: the lattice edges' iso-crossings are the fit points
  double crossingErrorScale;  ///< mm: PssParams::crossingError times the smallest spacing
  int crossingOrder;    ///< 1..4: PssParams::crossingOrder
  double maxShift;      ///< mm, bound on a projected voxel's shift
  int predictorIterations, correctorInnerIterations;
};
[[nodiscard]] PssConstants pssConstants(const PssParams& params, const Grid& grid);

/// Local frame and polynomial z = A x^2 + B y^2 + C x y + D over H(n, q) (paper 001, section 5.1).
struct LocalPolynomial {
  glm::dvec3 q{0.0}, u{1, 0, 0}, w{0, 1, 0}, n{0, 0, 1};
  double A = 0, B = 0, C = 0, D = 0;
  /// World point of the projection of q onto the polynomial: q + g(0,0) n.
  [[nodiscard]] glm::dvec3 projection() const { return q + D * n; }
  /// Unit normal of the polynomial surface above the local point (x, y).
  [[nodiscard]] glm::dvec3 normalAt(double x, double y) const;
};

/// Why a projection or a ray step ended (the kernels' STATUS_* values).
enum class PssStatus : std::uint8_t {
  Hit = kernel::STATUS_HIT,
  ZeroGradient = kernel::STATUS_ZERO_GRADIENT,      ///< no initial normal: |grad f(r)| vanished
  NoWeight = kernel::STATUS_NO_WEIGHT,              ///< all neighbour weights underflowed
  LeftBall = kernel::STATUS_LEFT_BALL,              ///< the ray-polynomial intersection left the ball of radius b
  NoIntersection = kernel::STATUS_NO_INTERSECTION,  ///< the ray missed the local polynomial
  GuardRejected = kernel::STATUS_GUARD_REJECTED,    ///< accepted by epsilon but failed the consistency test (not in the paper)
  Exhausted = kernel::STATUS_EXHAUSTED,             ///< the bound on restarts ran out
  Budget = kernel::STATUS_BUDGET,                   ///< the bound on loop iterations ran out (kernel::LOOP_BUDGET)
};

/// Work one projection did, so tests can assert that no loop ran past its bound.
struct IterationCounts {
  int predictor = 0;         ///< t / normal iterations of the predictor (<= predictorIterations)
  int corrector = 0;         ///< inner iterations over all corrector passes
  int brentEvaluations = 0;  ///< energy evaluations over all Brent minimisations
  int events = 0;            ///< kernel::EVENT_* bits: what the fits noticed on the way
  void takeMax(const IterationCounts& o);
};

/// Result of projecting one point r.
struct Projection {
  PssStatus status = PssStatus::NoWeight;
  LocalPolynomial poly;
  glm::dvec3 point{0.0};  ///< P(r): the projected point
  IterationCounts counts;
};

/// Predictor (WLS): t minimising eq. 3 with weights g_j about r, normal by covariance analysis
/// about q = r + t n, iterated; then the polynomial fit with weights g_j (paper 001, section 5.1).
[[nodiscard]] Projection predictorProject(const PssVolume& vol, const PssConstants& c, const glm::dvec3& r);

/// Corrector (MLS): t minimising eq. 4 with Q = a1 g_j + a2 g3 by Brent with derivatives, normal
/// from the Q-weighted covariance about P(r), iterated; final polynomial with weights Q.
[[nodiscard]] Projection correctorProject(const PssVolume& vol, const PssConstants& c, const Projection& predicted);

/// Full projection of r by the chosen method.
[[nodiscard]] Projection pssProject(const PssVolume& vol, const PssParams& params, const PssConstants& c,
                                    const glm::dvec3& r);

/// Per-candidate outcome of the ray logic (acceptance, re-intersection, guard).
struct RayStep {
  PssStatus status = PssStatus::Exhausted;
  glm::dvec3 hit{0.0};
  glm::dvec3 normal{0.0};
  int projections = 0;  ///< projections that completed (restarts included)
  IterationCounts worst;  ///< the largest counts of any one projection of this step (events: of all)
};

/// The per-fragment ray logic of paper 001, section 5.1, at a candidate r on the ray with unit
/// direction dir: accept r when ||P(r) - r|| <= epsilon, else restart from the ray-polynomial
/// intersection while it stays inside the ball of radius b around r (bounded), then the guard.
[[nodiscard]] RayStep pssRayStep(const PssVolume& vol, const PssParams& params, const PssConstants& c,
                                 const glm::dvec3& r, const glm::dvec3& dir);

/// The candidate test of the slice passes: the feature threshold of paper 001 (section 5.1) and,
/// for iso-surfaces, the distance band |v - f(r)| / |grad f(r)| <= band.
[[nodiscard]] bool isCandidate(const PssVolume& vol, const PssConstants& c, const glm::dvec3& r);

/// Parameter s of the ray r + s dir nearest to 0 where it meets the polynomial; false if none.
[[nodiscard]] bool intersectRayPolynomial(const LocalPolynomial& poly, const glm::dvec3& r, const glm::dvec3& dir,
                                          double& s);

}  // namespace isopoint
