// Analytic shapes: the ground truth that synthetic volumes are sampled from and images are
// measured against. All coordinates are world mm; synthetic grids use spacing 1, origin 0.
#pragma once

#include <memory>
#include <optional>

#include <glm/glm.hpp>

namespace isopoint {

/// A closed surface given analytically, with the volume value that samples it.
class Shape {
 public:
  virtual ~Shape() = default;
  /// Signed field: negative inside, zero on the surface; an exact signed distance where the
  /// shape has one (sphere, torus), a first-order estimate otherwise.
  [[nodiscard]] virtual double signedField(const glm::dvec3& p) const = 0;
  /// The sampled volume value at p; the surface is its iso-value isoValue().
  [[nodiscard]] virtual double value(const glm::dvec3& p) const = 0;
  /// Unsigned distance from p to the surface.
  [[nodiscard]] virtual double distance(const glm::dvec3& p) const = 0;
  /// Unit outward normal of the surface point nearest to p.
  [[nodiscard]] virtual glm::dvec3 normal(const glm::dvec3& p) const;
  /// The iso-value whose level set is the true surface.
  [[nodiscard]] virtual double isoValue() const { return 0.5; }
};

/// CT-like profile of a signed-distance shape: f = Phi(-sd / blur), so f = 0.5 on the surface.
[[nodiscard]] double ctProfile(double signedDistance, double blur);

/// Sphere of a given radius about a centre.
class Sphere final : public Shape {
 public:
  Sphere(const glm::dvec3& centre, double radius, double blur);
  [[nodiscard]] double signedField(const glm::dvec3& p) const override;
  [[nodiscard]] double value(const glm::dvec3& p) const override;
  [[nodiscard]] double distance(const glm::dvec3& p) const override;
  [[nodiscard]] glm::dvec3 normal(const glm::dvec3& p) const override;

 private:
  glm::dvec3 centre_;
  double radius_, blur_;
};

/// Torus around the z axis through the centre: major radius R, tube radius r.
class Torus final : public Shape {
 public:
  Torus(const glm::dvec3& centre, double majorRadius, double minorRadius, double blur);
  [[nodiscard]] double signedField(const glm::dvec3& p) const override;
  [[nodiscard]] double value(const glm::dvec3& p) const override;
  [[nodiscard]] double distance(const glm::dvec3& p) const override;

 private:
  glm::dvec3 centre_;
  double major_, minor_, blur_;
};

/// Spherical shell of mid radius R and thickness t: the difference of two blurred steps,
/// f = Phi((r - R + t/2) / blur) - Phi((r - R - t/2) / blur), as a blurred thin wall (a skull)
/// is sampled. Its surface at the iso-value `level` is the two spheres r = R +- x*, where x* solves
/// Phi((x + t/2) / blur) - Phi((x - t/2) / blur) = level (x* -> t/2 as the blur shrinks at level
/// 0.5; thinner as it grows); the signed field |r - R| - x* is its exact signed distance. Throws
/// std::invalid_argument where the peak Phi(t / (2 blur)) - Phi(-t / (2 blur)) does not exceed
/// the level (no surface) or the level is not in (0, 1).
class Shell final : public Shape {
 public:
  Shell(const glm::dvec3& centre, double radius, double thickness, double blur, double level = 0.5);
  [[nodiscard]] double signedField(const glm::dvec3& p) const override;
  [[nodiscard]] double value(const glm::dvec3& p) const override;
  [[nodiscard]] double distance(const glm::dvec3& p) const override;
  [[nodiscard]] glm::dvec3 normal(const glm::dvec3& p) const override;
  [[nodiscard]] double isoValue() const override { return level_; }
  /// Half the distance between the two spheres of the level (x* above).
  [[nodiscard]] double isoHalfThickness() const { return halfIso_; }

 private:
  glm::dvec3 centre_;
  double radius_, half_, blur_, level_, halfIso_ = 0.0;
};

/// Axis-aligned cube of half side `halfSide` about a centre: sharp edges and corners, the case
/// that a smooth fit rounds off. Its exact signed distance gives the CT profile.
class Cube final : public Shape {
 public:
  Cube(const glm::dvec3& centre, double halfSide, double blur);
  [[nodiscard]] double signedField(const glm::dvec3& p) const override;
  [[nodiscard]] double value(const glm::dvec3& p) const override;
  [[nodiscard]] double distance(const glm::dvec3& p) const override;

 private:
  glm::dvec3 centre_;
  double half_, blur_;
};

/// Marschner–Lobb test signal (Marschner & Lobb 1994, eq. 3) on [-1,1]^3 mapped onto the grid:
/// rho = (1 - sin(pi z / 2) + alpha (1 + cos(2 pi fM cos(pi r / 2)))) / (2 (1 + alpha)).
class MarschnerLobb final : public Shape {
 public:
  MarschnerLobb(const glm::dvec3& centre, double halfExtent, double alpha = 0.25, double fM = 6.0);
  [[nodiscard]] double signedField(const glm::dvec3& p) const override;
  [[nodiscard]] double value(const glm::dvec3& p) const override;
  /// Distance by Newton projection onto rho = 0.5 (a few steps along the gradient).
  [[nodiscard]] double distance(const glm::dvec3& p) const override;

 private:
  [[nodiscard]] glm::dvec3 gradient(const glm::dvec3& p) const;
  glm::dvec3 centre_;
  double half_, alpha_, fM_;
};

/// First crossing of the true surface along a ray in [tMin, tMax] (marched in steps of `step`,
/// refined by bisection); empty when the ray does not cross it.
[[nodiscard]] std::optional<double> firstSurfaceCrossing(const Shape& shape, const glm::dvec3& origin,
                                                         const glm::dvec3& dir, double tMin, double tMax,
                                                         double step);

}  // namespace isopoint
