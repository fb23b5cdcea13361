// Normals for point clouds that have none (scans such as the Stanford bunny), so that SLIM (paper
// 002), which fits oriented points, can be built from them: PCA over each point's k nearest
// neighbours, then one consistent side per connected piece of surface by propagation over the
// neighbour graph (Hoppe, DeRose, Duchamp, McDonald, Stuetzle 1992, "Surface reconstruction from
// unorganized points", section 3.3).
#pragma once

#include <cstddef>

#include <glm/glm.hpp>

#include "core/point_cloud.h"
#include "core/solvers.h"

namespace isopoint {

/// Eigen-decomposition of a symmetric 3x3 matrix: values ascending, column i of `vectors` the unit
/// eigenvector of values[i]; the columns are orthonormal.
struct SymmetricEigen3 {
  glm::dvec3 values{0.0};
  glm::dmat3 vectors{1.0};
};

/// Eigenvalues and eigenvectors of a finite symmetric 3x3 matrix by cyclic Jacobi rotations, which
/// stay accurate and orthonormal for repeated and zero eigenvalues (inverse power does not).
[[nodiscard]] SymmetricEigen3 symmetricEigen(const glm::dmat3& a);

/// The tangent plane of a neighbourhood by PCA (Hoppe 1992 section 3.2) as a stream (DESIGN.md
/// style rule 2): init, add each point, finalize.
class PcaNormalFit {
 public:
  /// Forgets every point added.
  void init();
  /// Adds one point of the neighbourhood.
  void add(const glm::dvec3& p);
  /// Fits the plane: Ok; TooFewNeighbours under 3 points; Singular when the points are coincident
  /// or collinear (no plane is defined), judged against the points' spread and float resolution.
  [[nodiscard]] FitStatus finalize();
  /// Unit eigenvector of the smallest eigenvalue of the covariance (either side); a plane normal
  /// only where finalize() gave Ok.
  [[nodiscard]] glm::dvec3 normal() const { return normal_; }

 private:
  // Sums of the points relative to the first one added, so that clouds far from the origin keep
  // their small spreads (a shifted one-pass covariance).
  glm::dvec3 origin_{0.0};
  glm::dvec3 sum_{0.0};
  glm::dmat3 outer_{0.0};
  double maxAbsCoordinate_ = 0.0;
  std::size_t count_ = 0;
  glm::dvec3 normal_{0.0, 0.0, 1.0};
};

struct NormalEstimationParams {
  /// Neighbours of each point besides the point itself: PCA runs over the point and its k nearest
  /// others (k + 1 points), and the orientation graph joins each point to those k. At least 2;
  /// clouds of at most k points use all the others.
  int k = 10;
};

/// What estimateNormals did; oriented + unoriented = the cloud's size.
struct NormalEstimate {
  std::size_t oriented = 0;    ///< PCA normals oriented by propagation from their component's seed
  std::size_t unoriented = 0;  ///< given the fallback normal: degenerate points, and those of components under k points
  std::size_t degenerate = 0;  ///< of the unoriented, those whose neighbourhood was coincident or collinear
  std::size_t components = 0;  ///< connected components of the neighbour graph that were oriented (k points or more)
};

/// Fills cloud.normals (replacing any) with one finite unit normal per point: PCA over the k
/// nearest neighbours, oriented consistently over the neighbour graph (Hoppe 1992) and outwards per
/// component; points that cannot be oriented face away from the cloud's bounding-box centre (their
/// PCA normal where it exists, else that direction itself).
/// Deterministic whatever the thread count. Throws std::invalid_argument for fewer than 3 points,
/// a non-finite position or k < 2.
NormalEstimate estimateNormals(PointCloud& cloud, const NormalEstimationParams& p = {});

}  // namespace isopoint
