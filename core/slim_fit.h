// Building a SLIM model from oriented points (paper 002 section 2): local polynomial fits in a
// surfel frame, the radius of each surfel by the MDL energy E(r) (eq. 3) over sliding golden
// triplets (eq. 4-5), gamma-coverage of the input by the overlap measure over the paper's levels
// of ever finer triplets, and a tree of the leaves under coarse covers under one enclosing root
// ball.
//
// Where this goes beyond the paper: (1) when E still falls at a triplet's largest radius, its
// minimum lies above the triplet, where the ever finer triplets of later levels cannot reach it;
// the surfel becomes a leaf at the minimum found by following E upwards (a sphere's quadratic
// surfels want radii above r0 = L / 10). (2) Centres are fitted in batches of uncovered points
// at least r_r apart, in parallel; a surfel of radius <= r_r covers only within alpha r_r, so
// none of the batch could have covered another's centre and the result is that of picking them
// one by one (a leaf that followed E above r_r may overlap its batch neighbours more). (3) Internal surfels of a level count in
// that level's coverage, so a level ends when each point is covered by leaves or by the level's
// internal surfels; the next level starts from the points leaves leave uncovered. (4) Those
// internal surfels are not covers of the surface (most leaves sit directly under the root), so
// they do not go into the model: above the leaves stand coarse covers built bottom-up, each
// surfel standing for a cluster of the level below and fitted to the leaf centres in a ball that
// holds the cluster's (core/slim_fit.cpp coverAbove), which level of detail can draw in place of
// their subtrees (core/slim_lod.h).
//
// Sign convention: a surfel's implicit function is f(x) = w - poly(u, v) with (u, v, w) the
// coordinates of x in the surfel frame; n (the w axis) follows the input normals, so f > 0 on the
// side the normals point to (outside for outward normals). f < 0 inside is not guaranteed.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "core/kd_tree.h"
#include "core/point_cloud.h"
#include "core/slim.h"
#include "core/solvers.h"

namespace isopoint {

struct SlimFitParams {
  int degree = 2;       ///< of poly(u, v): 1, 2 or 3
  /// T_err of eq. 3 in mm; 0 picks the default: 3 x the mean point spacing (SlimNeighbourhood).
  double tErr = 0.0;
  int levels = 12;      ///< at most this many levels; the last one makes every surfel a leaf
  unsigned seed = 1;    ///< of the random choice of centres among uncovered points
  /// Slabs along the bounding box's longest axis the build runs in one after another (paper 002's
  /// David statue, whose points did not fit in memory at once); 1: the whole cloud at once; 0:
  /// chosen by the caller from the memory budget (slimSlabsFor), read by buildSlim as 1.
  int slabs = 1;
};

/// Level-of-detail covers above the leaves stop at this many surfels (core/slim_fit.cpp).
constexpr std::size_t kSlimTopCover = 16;
/// A cover's clusters gather the level below's centres within this many of its median radii,
/// whose normals agree with the cluster's first to this cosine at least.
constexpr double kSlimCoverSpread = 1.5;
constexpr double kSlimCoverNormalAgreement = 0.7;

/// What the build holds per input point beyond the cloud itself: the k-d tree, the two overlap
/// measures, the batch marks and orders (measured: `slim build` of 2 M points rose 109 MB above
/// its resident size at the build's start).
constexpr double kSlimBuildBytesPerPoint = 56.0;

/// The slabs a build of `points` needs to stay within `bytesFree` (what the budget leaves once
/// the cloud is loaded): 1 when the whole build fits, else enough that a slab's share of the
/// points plus its overlap, copied, with its own build's structures fits; at most 64.
[[nodiscard]] int slimSlabsFor(std::size_t points, double bytesFree);

/// Called after each batch of surfels with the fraction of input points covered by leaves so far.
using SlimProgress = std::function<void(double coveredFraction)>;

/// The local fit of paper 002 section 2 at a centre and a radius.
struct SlimLocalFit {
  FitStatus status = FitStatus::TooFewNeighbours;
  Surfel surfel;       ///< centre, frame, radius and coefficients (leaf and links unset)
  double error = 0.0;  ///< e(r): the weighted RMS of w_i - poly(u_i, v_i) over the ball
  int points = 0;      ///< input points with a non-zero weight
};

/// Fits the surfel of radius r at `centre`: n = normalised G-weighted mean of the input normals in
/// the ball, the frame (u, v, n), and the weighted least-squares poly(u, v) of the given degree
/// with weights G(|p - c| / r). TooFewNeighbours below twice as many weighted points as
/// coefficients (the residual would measure an interpolation, not the surface); Singular when
/// the normals cancel or the normal equations lose rank. `scratch` holds the ball's indices.
[[nodiscard]] SlimLocalFit fitSlimSurfel(const PointCloud& cloud, const KdTree& tree, const glm::dvec3& centre, double r,
                                         int degree, std::vector<std::uint32_t>& scratch);

/// What the fitter takes from each point's ten nearest neighbours, over all points.
struct SlimNeighbourhood {
  /// lambda of eq. 3: the mean over the points of the smallest eigenvalue of the covariance of
  /// each point with its ten nearest neighbours (mm^2).
  double lambda = 0.0;
  /// The mean distance of a point to its six nearest others (mm): the average spacing that
  /// meanPointSpacing estimates, here exact over every point.
  double spacing = 0.0;
  std::size_t points = 0;  ///< how many points the means are over
};

/// The neighbourhood statistics of a cloud of at least 11 points (tree built on its positions),
/// over every point or, given `counted` (one flag a point), over the flagged ones only (a slab's
/// own points, whose neighbours may lie in its overlap).
[[nodiscard]] SlimNeighbourhood slimNeighbourhood(const PointCloud& cloud, const KdTree& tree,
                                                  const std::vector<char>* counted = nullptr);

/// The MDL energy E(r) = e(r)^2 + lambda (T_err / r)^2 of paper 002, eq. 3.
[[nodiscard]] inline double slimEnergy(double e, double lambda, double tErr, double r) {
  return e * e + lambda * (tErr / r) * (tErr / r);
}

/// Builds the SLIM model of an oriented point cloud (positions and unit normals). With
/// params.slabs > 1 the cloud is cut across its longest axis into that many slabs of equal
/// width, built one after another, each from its own points and those within r0 = L / 10 of it
/// (the overlap its balls reach into), its centres and coverage among its own points only and
/// the previous slab's leaves counted in that coverage; lambda and T_err are the whole cloud's
/// (summed over the slabs' own points first), and one tree links the slabs' surfels under one
/// root. Throws
/// std::invalid_argument for a cloud without normals, with non-finite values, with fewer than 11
/// points (lambda needs ten neighbours), with a zero bounding-box diagonal (all points coincident), or
/// for a degree outside 1-3, a negative T_err or levels < 1. Deterministic for a given seed.
[[nodiscard]] SlimModel buildSlim(const PointCloud& cloud, const SlimFitParams& params = {},
                                  const SlimProgress& progress = {});

}  // namespace isopoint
