// Paper 000's pre-sampling (Chhugani & Kumar, "Budget Sampling of Parametric Surface Patches",
// I3D 2003, section 3): per Bezier patch, an ordered list of domain samples, each prefix of which
// is the patch's best sample set of that size, with the radius that makes spheres at the prefix's
// surface points cover the patch (Claim 2). The renderer's budget allocation (section 4) only
// looks up prefixes, so everything expensive happens here, once per model.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include <glm/glm.hpp>

#include "core/patches.h"

namespace isopoint {

/// The domain grid samples live on: u = value / kSampleGridMax (section 5 stores a byte per
/// coordinate, "more than enough tessellation").
constexpr int kSampleGridMax = 255;
/// The stored value of the largest radius of a patch (section 5: two bytes per deviation).
constexpr int kRadiusUnitsMax = 65535;

/// One pre-computed sample as the paper stores it: 6 bytes.
struct PackedSample {
  std::uint8_t u, v;           ///< domain position, u = value / 255
  std::uint16_t prefixRadius;  ///< D_n: the covering radius of the prefix that ends with this sample (the samples 0..n), quantised upward (ceil) in units of PatchSamples::radiusScale / 65535, made non-increasing along the list
  std::uint16_t sphereRadius;  ///< the radius of the sphere this sample was inserted for, PieceSphere::cover (same units; 0 for the four corners)
};
static_assert(sizeof(PackedSample) == 6);

/// The stored value for an object-space radius: the smallest whose decoded radius is >= radius
/// (quantisation errs upward, so a prefix never claims less than it needs). 0 when scale is 0.
[[nodiscard]] std::uint16_t quantiseRadius(double radius, double scale);
/// The object-space radius of a stored value: value / 65535 * scale.
[[nodiscard]] double dequantiseRadius(std::uint16_t value, double scale);

/// A patch's samples: 0..3 are the domain corners (0,0), (1,0), (1,1), (0,1), the first
/// triangulation splitting the square along the diagonal from (0,0) to (1,1).
struct PatchSamples {
  std::vector<PackedSample> samples;  ///< insertion order: any prefix of length n >= 4 is the patch's best n samples
  double radiusScale = 0;             ///< object length of a stored value 65535 (the largest radius of this patch)
  bool reachedD0 = true;              ///< false when the 8-bit domain grid (or maxSamplesPerPatch) ran out before every sphere was below d0
  /// Covering radius (object units) of the first n samples (n >= 4; n clamped to 4..size); never below the true value.
  [[nodiscard]] double prefixRadius(std::size_t n) const;
  /// The fewest samples (>= 4, <= size) whose prefix radius is <= radius: binary search over the
  /// stored radii; size() when even the whole list is coarser.
  [[nodiscard]] std::size_t prefixFor(double radius) const;
};

/// What "Delaunay" means for the domain triangulation. Section 3.1 triangulates (u, v) itself; on
/// a patch whose surface stretches u and v unequally (the teapot's rim: 8 to 1) its triangles are
/// long and thin on the surface, their spheres are set by the long side, and the samples crowd
/// along the short one. The surface metrics make the triangles well shaped on the surface instead:
/// for the teapot at its default d0, Domain takes 129,771 samples, Surface 94,813, Local 78,592.
enum class SampleMetric {
  Domain,   ///< the paper's: Delaunay in (u, v)
  Surface,  ///< Delaunay in (a u, b v), one pair of small integers per patch from its mean |F_u| : |F_v|
  Local,    ///< each insertion flips edges under the first fundamental form at the triangle it
            ///< refines: also where no one map fits the patch (|F_u| : |F_v| runs from 0.1 to
            ///< infinity over the teapot's bottom, which collapses to a point at one edge)
};

struct PresampleOptions {
  double d0 = 0;                            ///< refine until every sphere radius is <= d0 (object units); <= 0: defaultD0(set)
  std::size_t maxSamplesPerPatch = 65536;   ///< at most this many samples per patch (at least the 4 corners)
  SampleMetric metric = SampleMetric::Local;  ///< the Delaunay criterion of the domain triangulation
};

/// The sphere that bounds the surface over one domain triangle, as section 3.2 builds it.
struct PieceSphere {
  glm::dvec2 q{0.0};           ///< the domain point under the flat centre: where the triangle's next sample goes
  glm::dvec3 flatCentre{0.0};  ///< Q: circumcentre of F(p1) F(p2) F(p3), or its longest edge's midpoint (collinear, obtuse)
  double flatRadius = 0;       ///< r_q
  glm::dvec3 centre{0.0};      ///< R = F(q)
  double radius = 0;           ///< r: >= sqrt(r_q^2 + |RQ|^2) and >= |F(p) - R| for every p in the triangle
  double cover = 0;            ///< >= radius and >= min_i |F(p) - F(p_i)| for every p in the triangle: what spheres at the corners need (Claim 2)
};

/// The bounding sphere of the surface over the domain triangle (corners in [0, 1]^2, any orientation, not degenerate).
[[nodiscard]] PieceSphere pieceSphere(const BezierPatch& patch, const std::array<glm::dvec2, 3>& domain);

/// Section 3.1 for one patch: refine the (under `metric`) Delaunay triangulation of the domain
/// samples at its largest sphere until every sphere is <= d0, maxSamples are placed or the 8-bit
/// grid runs out. Throws std::invalid_argument for a patch validatePatchSet refuses.
[[nodiscard]] PatchSamples presamplePatch(const BezierPatch& patch, double d0, std::size_t maxSamples = 65536,
                                         SampleMetric metric = SampleMetric::Local);

/// Per patch, in parallel over patches (TBB parallel_for), progress through the callback (fraction
/// done, may be empty; called from worker threads, one call at a time). Throws std::invalid_argument
/// for a set validatePatchSet refuses; an empty set gives an empty list.
[[nodiscard]] std::vector<PatchSamples> presamplePatches(const PatchSet& set, const PresampleOptions& options,
                                                         const std::function<void(double)>& progress = {});

/// defaultD0's share of the control box diagonal: for the teapot (diagonal 8.28) d0 = 0.0222 and
/// 129,771 samples, the paper's table 1 has 129,273. A fraction of the size keeps the density
/// independent of the model's units; the sample count grows as 1 / d0^2.
constexpr double kDefaultD0Fraction = 0.00268;
/// The default d0 for a set: kDefaultD0Fraction of its control box diagonal (0 for an empty set).
[[nodiscard]] double defaultD0(const PatchSet& set);
/// The d0 that gives a metric about the samples the paper's domain metric gets at defaultD0 (the
/// paper's density as a sample count): the surface metrics need fewer samples for the same radius,
/// so their d0 is smaller (teapot: 129,273 samples at 0.00209 of the diagonal with Local, 0.00230 with Surface).
[[nodiscard]] double defaultD0(const PatchSet& set, SampleMetric metric);

}  // namespace isopoint
