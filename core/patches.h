// Tensor-product Bezier patches (paper 000's input): what the BPT, Newell and RenderMan readers
// produce and what the spline methods (budget-sampled points, the tessellated reference) draw.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/point_cloud.h"
#include "core/triangle_mesh.h"

namespace isopoint {

/// The largest degree in u or v a patch may have (a reader refuses more: no file needs it, and the
/// de Casteljau cost grows with its square).
constexpr int kMaxPatchDegree = 15;

/// One m x n Bezier patch: control[i * (degreeV + 1) + j] is the point of Bernstein index i in u
/// and j in v. Its outward side is that of dF/du x dF/dv (readers reorder the points to keep it so).
struct BezierPatch {
  int degreeU = 3, degreeV = 3;
  std::vector<glm::dvec3> control;
  [[nodiscard]] const glm::dvec3& at(int i, int j) const { return control[std::size_t(i) * std::size_t(degreeV + 1) + std::size_t(j)]; }
};

/// A model made of patches, in world units (mm for the metrics).
struct PatchSet {
  std::vector<BezierPatch> patches;
  /// The control points' box: it holds every patch (the convex hull property).
  [[nodiscard]] Bounds bounds() const;
  [[nodiscard]] std::size_t controlPointCount() const;
  /// Bytes the control points take.
  [[nodiscard]] double memoryBytes() const;
};

/// F(u, v) and, when asked, its partial derivatives (de Casteljau in both directions).
[[nodiscard]] glm::dvec3 evaluatePatch(const BezierPatch& patch, double u, double v, glm::dvec3* du = nullptr,
                                       glm::dvec3* dv = nullptr);
/// The unit outward normal at (u, v). Where dF/du x dF/dv vanishes (a collapsed edge, as at the
/// teapot's lid apex and bottom centre) it is the limit taken from points stepped towards the
/// domain centre; (0, 0, 0) only for a patch that is degenerate everywhere near (u, v).
[[nodiscard]] glm::dvec3 patchNormal(const BezierPatch& patch, double u, double v);

/// Reverses the patch's u direction: the same surface with its outward side turned over.
void flipPatch(BezierPatch& patch);
/// The volume the set encloses by the divergence theorem (sum over patches of (F - c) . (F_u x F_v) / 3
/// on a 16 x 16 midpoint rule, c the box centre): positive when the normals face out of a closed model.
[[nodiscard]] double signedVolume(const PatchSet& set);
/// Turns every patch over when signedVolume() is negative, so that a closed (or nearly closed, like the
/// teapot) model's normals face out. The formats carry no orientation convention of their own (Newell's
/// teapot is inward in ours). Returns whether it turned them.
bool orientOutward(PatchSet& set);

/// Where patches meet: for each patch edge (0: v = 0, 1: u = 1, 2: v = 1, 3: u = 0, each run by t
/// from 0 to 1) the edge of another patch with the same end points and midpoint (within 1e-6 of the
/// set's diagonal), in either direction. Normals near a shared edge are blended with the neighbour's
/// (paper 000 section 5: over a band of eps in the domain), so a seam shades as one surface.
class PatchSeams {
 public:
  explicit PatchSeams(const PatchSet& set);
  /// patchNormal of patch i at (u, v), blended towards the neighbour's normal across each shared edge
  /// within eps: half and half on the edge, the patch's own at eps and beyond.
  [[nodiscard]] glm::dvec3 normal(std::size_t patch, double u, double v, double eps = 0.005) const;
  /// Shared edges found (each counted from both sides).
  [[nodiscard]] std::size_t linkCount() const;

 private:
  struct Link {
    int patch = -1;  ///< the neighbour, -1: none
    int edge = 0;    ///< its edge
    bool reversed = false;
  };
  const PatchSet& set_;
  std::vector<std::array<Link, 4>> links_;
};

/// Throws std::invalid_argument with the reason unless every patch has degrees in 1..kMaxPatchDegree,
/// (degreeU + 1)(degreeV + 1) control points, all finite, and the set is not empty.
void validatePatchSet(const PatchSet& set);

/// Triangles of every patch evaluated on a (steps + 1)^2 grid of its domain, with the patch normals
/// per vertex: the reference image of the spline mode (`--method tessellate`) and its baseline.
struct PatchTessellation {
  TriangleMesh mesh;
  std::vector<glm::vec3> normals;  ///< one per mesh position
};
[[nodiscard]] PatchTessellation tessellatePatches(const PatchSet& set, int steps);

/// The Utah teapot: Newell's 1975 control points (32 bicubic patches, z up), the spline mode's
/// embedded default.
[[nodiscard]] PatchSet utahTeapot();

}  // namespace isopoint
