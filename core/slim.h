// SLIM: sparse low-degree implicit surfels (paper 002, Ohtake, Belyaev, Alexa). A model is a tree
// of surfels s = (c, r, f): a ball of centre c and radius r, and a local polynomial surface
// f(x) = w - poly(u, v) = 0 in the surfel's frame (u, v, w) with origin c (paper 002, eq. 1-2).
// Leaves cover the input points; internal surfels are coarser levels of the hierarchy used for
// level of detail. This header holds the types and the closed-form pieces shared by the fitter,
// the CPU blend, the file format and the GL renderer.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "core/point_cloud.h"

namespace isopoint {

/// Monomials of poly(u, v) in coefficient order: 1, u, v, u^2, u v, v^2, u^3, u^2 v, u v^2, v^3.
/// Degree 1 uses the first 3, degree 2 the first 6, degree 3 all 10.
constexpr int kSlimMaxCoefficients = 10;
[[nodiscard]] constexpr int slimCoefficientCount(int degree) { return degree == 1 ? 3 : degree == 2 ? 6 : 10; }

/// alpha of paper 002 section 2-3: weights and stage-1 regions use R = alpha r.
constexpr double kSlimAlpha = 2.0 / 3.0;
/// gamma of paper 002 section 2: a point is covered when the overlap measure reaches it.
constexpr double kSlimGamma = 0.1;

struct Surfel {
  glm::dvec3 centre{0.0};
  glm::dvec3 u{1, 0, 0}, v{0, 1, 0}, n{0, 0, 1};  ///< right-handed orthonormal frame; n is the outward normal (w axis)
  double radius = 0.0;                            ///< r: the support ball
  std::array<double, kSlimMaxCoefficients> coefficients{};  ///< of poly(u, v), unused ones zero
  std::int32_t level = 0;                         ///< 0 = root, 1 = coarsest fitted level, ...
  std::int32_t parent = -1;                       ///< index of the parent surfel, -1 for the root
  std::int32_t firstChild = -1, childCount = 0;   ///< children are surfels[firstChild, firstChild + childCount)
  bool leaf = true;                               ///< a leaf surfel (its radius is an essential minimum of E(r))
  /// An internal surfel of a level-of-detail cover (core/slim_fit.h): its surface stands for its
  /// subtree's where it projects small enough (core/slim_lod.h). Never set on a leaf or the root.
  bool cover = false;
};

/// A SLIM model: surfels ordered by level (parents before children), the polynomial degree they
/// share, and the parameters they were fitted with.
struct SlimModel {
  int degree = 2;
  double tErr = 0.0;        ///< T_err of the finest level (mm)
  double alpha = kSlimAlpha;
  std::vector<Surfel> surfels;
  std::int32_t root = -1;   ///< the ball enclosing all, or -1 for a flat (single-level) model

  [[nodiscard]] std::size_t size() const { return surfels.size(); }
  [[nodiscard]] std::size_t leafCount() const {
    std::size_t count = 0;
    for (const Surfel& s : surfels) count += s.leaf;
    return count;
  }
  /// Box of the leaf balls (what the camera frames).
  [[nodiscard]] Bounds bounds() const {
    Bounds b;
    for (const Surfel& s : surfels)
      if (s.leaf) b.add(s.centre - glm::dvec3(s.radius)), b.add(s.centre + glm::dvec3(s.radius));
    return b;
  }
};

/// poly(u, v) with the model's coefficient order.
[[nodiscard]] inline double slimPoly(const std::array<double, kSlimMaxCoefficients>& a, double u, double v) {
  return a[0] + a[1] * u + a[2] * v + a[3] * u * u + a[4] * u * v + a[5] * v * v + a[6] * u * u * u +
         a[7] * u * u * v + a[8] * u * v * v + a[9] * v * v * v;
}

/// The first derivatives (d/du, d/dv) of poly(u, v): with n they give the gradient of f = w - poly.
[[nodiscard]] inline glm::dvec2 slimPolyGradient(const std::array<double, kSlimMaxCoefficients>& a, double u, double v) {
  return {a[1] + 2.0 * a[3] * u + a[4] * v + 3.0 * a[6] * u * u + 2.0 * a[7] * u * v + a[8] * v * v,
          a[2] + a[4] * u + 2.0 * a[5] * v + a[7] * u * u + 2.0 * a[8] * u * v + 3.0 * a[9] * v * v};
}

/// The second derivatives (d2/du2, d2/du dv, d2/dv2) of poly(u, v), for curvature.
[[nodiscard]] inline glm::dvec3 slimPolyHessian(const std::array<double, kSlimMaxCoefficients>& a, double u, double v) {
  return {2.0 * a[3] + 6.0 * a[6] * u + 2.0 * a[7] * v, a[4] + 2.0 * a[7] * u + 2.0 * a[8] * v,
          2.0 * a[5] + 2.0 * a[8] * u + 6.0 * a[9] * v};
}

/// A range [lo, hi] holding poly(u, v) over the disc u^2 + v^2 <= R^2, for the renderer's
/// footprint of a surfel's surface (the surface inside its ball lies within [lo, hi] of its
/// tangent plane). Every point of the disc lies within d = step / sqrt(2) of a node of a grid of
/// spacing step = R / 8 that lies within R + step of the centre, and there, by Taylor's theorem,
/// |poly(x) - poly(node)| <= |grad poly(node)| d + |Hessian|max d^2 / 2.
[[nodiscard]] inline glm::dvec2 slimPolyRangeOverDisc(const std::array<double, kSlimMaxCoefficients>& a, double R) {
  constexpr int kSteps = 8;
  const double step = R / kSteps, reach = R + step, d = step * std::sqrt(0.5);
  // The Hessian's entries over the square of half-width reach, each term at its largest; their
  // Frobenius norm bounds its spectral norm.
  const double huu = 2.0 * std::abs(a[3]) + (6.0 * std::abs(a[6]) + 2.0 * std::abs(a[7])) * reach;
  const double huv = std::abs(a[4]) + 2.0 * (std::abs(a[7]) + std::abs(a[8])) * reach;
  const double hvv = 2.0 * std::abs(a[5]) + (2.0 * std::abs(a[8]) + 6.0 * std::abs(a[9])) * reach;
  const double curvatureMargin = 0.5 * std::sqrt(huu * huu + 2.0 * huv * huv + hvv * hvv) * d * d;
  double lo = a[0], hi = a[0];
  for (int i = -kSteps - 1; i <= kSteps + 1; ++i)
    for (int j = -kSteps - 1; j <= kSteps + 1; ++j) {
      const double u = i * step, v = j * step;
      if (u * u + v * v > reach * reach) continue;
      const double w = slimPoly(a, u, v), slope = glm::length(slimPolyGradient(a, u, v)) * d;
      lo = std::min(lo, w - slope), hi = std::max(hi, w + slope);
    }
  return {lo - curvatureMargin, hi + curvatureMargin};
}

/// The weight G(d / R) of paper 002 (a Gaussian-like function whose tails are splined to zero):
/// the quadratic B-spline b(1.5 d / R) of the MPU implicits (Ohtake et al. 2003), 1 at d = 0,
/// C1, zero for d >= R.
[[nodiscard]] inline double slimWeight(double d, double R) {
  if (!(R > 0.0)) return 0.0;
  const double t = 1.5 * d / R;
  if (t >= 1.5) return 0.0;
  const double b = t < 0.5 ? 0.75 - t * t : 0.5 * (1.5 - t) * (1.5 - t);
  return b / 0.75;
}

}  // namespace isopoint
