// The CPU reference of SLIM rendering (paper 002 section 3): along a ray, stage 1 finds the
// nearest intersection g^ with a leaf surfel's surface f_i = 0 inside its alpha-shrunk ball;
// stage 2 blends, over the leaves whose full balls contain g^, each surfel's intersection q_i
// nearest to g^ (within r_i / 4 of it: beyond the paper) with weights G(|q_i - c_i| / (alpha r_i)) (eq. 6), their unit gradients (eq. 7)
// and their curvature tensors (the matrix-valued D of eq. 8). Double precision throughout: the
// GL renderer is checked against it.
//
// Curvature sign convention: with respect to the outward normal n (the direction the input
// normals point to), convex is positive: a sphere of radius R has H = +1/R and K = 1/R^2.
#pragma once

#include <vector>

#include <glm/glm.hpp>

#include "core/camera.h"
#include "core/slim.h"

namespace isopoint {

/// A bounding-volume hierarchy over a model's leaf balls, for ray and point queries.
class SlimIndex {
 public:
  /// Indexes the leaf surfels of `model`; it keeps indices only, so queries take the same model.
  explicit SlimIndex(const SlimModel& model);
  /// Indexes the given surfels of `model` (a level-of-detail cut, core/slim_lod.h) in place of its leaves.
  SlimIndex(const SlimModel& model, std::vector<int> surfels);

  /// Clears `out` and fills it with the leaves whose ball of radius scale r_i the ray meets at t >= 0.
  void alongRay(const SlimModel& model, const Ray& ray, double scale, std::vector<int>& out) const;
  /// Clears `out` and fills it with the leaves whose ball holds x (|x - c_i| < r_i).
  void containing(const SlimModel& model, const glm::dvec3& x, std::vector<int>& out) const;
  [[nodiscard]] std::size_t leafCount() const { return items_.size(); }

 private:
  struct Node {
    glm::dvec3 lo, hi;         // box of the full balls below
    int first = 0, count = 0;  // items_[first, first + count) for a leaf node, else count = 0
    int right = 0;             // the second child of an inner node (the first follows it)
  };
  int build(const SlimModel& model, int first, int count);
  // Calls visit(surfel index) for the items of every node whose box meets(lo, hi) accepts.
  template <class Meets, class Visit>
  void walk(Meets meets, Visit visit) const;
  std::vector<Node> nodes_;
  std::vector<int> items_;  // surfel indices
};

/// What a blended hit knows beyond its position and normal.
struct SlimHitInfo {
  double t = 0.0;                ///< ray parameter of the blended hit q (eq. 6)
  double stage1T = 0.0;          ///< ray parameter of g^, the stage-1 hit
  int stage1Surfel = -1;         ///< the surfel g^ lies on
  int blended = 0;               ///< surfels with a non-zero weight in eq. 6
  double weightSum = 0.0;        ///< sum of their weights
  double meanCurvature = 0.0;    ///< H, blended (see the sign convention above)
  double gaussianCurvature = 0.0;  ///< K, blended
  double maxCurvature = 0.0;     ///< kmax = H + sqrt(H^2 - K), the larger principal curvature
  double minCurvature = 0.0;     ///< kmin = H - sqrt(H^2 - K)
  glm::dvec3 maxDirection{0.0};  ///< unit tangent along which the surface bends by kmax (any at an umbilic)
};

/// Intersections of the ray with surfel s's surface f = 0 for t in [t0, t1], in increasing t
/// (up to 3: f is a cubic in t); tangent double roots are not reported.
[[nodiscard]] int slimSurfelRoots(const Surfel& s, const Ray& ray, double t0, double t1, double roots[3]);

/// Casts a ray at a SLIM model (paper 002 section 3): false when stage 1 finds no leaf surface;
/// else the blended hit (eq. 6), its unit outward normal (eq. 7) and, when info is given, the
/// blended curvatures.
[[nodiscard]] bool slimRayHit(const SlimModel& model, const SlimIndex& index, const Ray& ray, glm::dvec3& hit,
                              glm::dvec3& normal, SlimHitInfo* info = nullptr);

}  // namespace isopoint
