#include "core/shapes.h"

#include <cmath>
#include <stdexcept>

namespace isopoint {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

double ctProfile(double signedDistance, double blur) {
  // Phi(-sd/blur) with Phi the standard normal CDF.
  return 0.5 * std::erfc(signedDistance / (blur * std::sqrt(2.0)));
}

glm::dvec3 Shape::normal(const glm::dvec3& p) const {
  const double e = 1e-4;
  glm::dvec3 g(signedField(p + glm::dvec3(e, 0, 0)) - signedField(p - glm::dvec3(e, 0, 0)),
               signedField(p + glm::dvec3(0, e, 0)) - signedField(p - glm::dvec3(0, e, 0)),
               signedField(p + glm::dvec3(0, 0, e)) - signedField(p - glm::dvec3(0, 0, e)));
  double len = glm::length(g);
  return len > 0 ? g / len : glm::dvec3(0, 0, 1);
}

Sphere::Sphere(const glm::dvec3& centre, double radius, double blur)
    : centre_(centre), radius_(radius), blur_(blur) {}
double Sphere::signedField(const glm::dvec3& p) const { return glm::length(p - centre_) - radius_; }
double Sphere::value(const glm::dvec3& p) const { return ctProfile(signedField(p), blur_); }
double Sphere::distance(const glm::dvec3& p) const { return std::abs(signedField(p)); }
glm::dvec3 Sphere::normal(const glm::dvec3& p) const {
  glm::dvec3 d = p - centre_;
  double len = glm::length(d);
  return len > 0 ? d / len : glm::dvec3(0, 0, 1);
}

Torus::Torus(const glm::dvec3& centre, double majorRadius, double minorRadius, double blur)
    : centre_(centre), major_(majorRadius), minor_(minorRadius), blur_(blur) {}
double Torus::signedField(const glm::dvec3& p) const {
  glm::dvec3 d = p - centre_;
  double q = std::hypot(d.x, d.y) - major_;
  return std::hypot(q, d.z) - minor_;
}
double Torus::value(const glm::dvec3& p) const { return ctProfile(signedField(p), blur_); }
double Torus::distance(const glm::dvec3& p) const { return std::abs(signedField(p)); }

Shell::Shell(const glm::dvec3& centre, double radius, double thickness, double blur, double level)
    : centre_(centre), radius_(radius), half_(0.5 * thickness), blur_(blur), level_(level) {
  const auto profile = [this](double x) { return ctProfile(x - half_, blur_) - ctProfile(x + half_, blur_); };
  if (!(level > 0.0 && level < 1.0)) throw std::invalid_argument("the shell's level must lie in (0, 1)");
  if (!(profile(0.0) > level)) throw std::invalid_argument("the shell's peak value does not reach its level: too thin for its blur");
  // The profile falls monotonically for x > 0 and towards 0 far out.
  double lo = 0.0, hi = half_ + blur_;
  while (profile(hi) > level) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-15 * (1.0 + hi); ++i) {
    const double mid = 0.5 * (lo + hi);
    (profile(mid) > level ? lo : hi) = mid;
  }
  halfIso_ = 0.5 * (lo + hi);
}
double Shell::signedField(const glm::dvec3& p) const { return std::abs(glm::length(p - centre_) - radius_) - halfIso_; }
double Shell::value(const glm::dvec3& p) const {
  const double x = glm::length(p - centre_) - radius_;
  return ctProfile(x - half_, blur_) - ctProfile(x + half_, blur_);
}
double Shell::distance(const glm::dvec3& p) const { return std::abs(signedField(p)); }
glm::dvec3 Shell::normal(const glm::dvec3& p) const {
  // Outward from the wall's material: away from the centre on the outer sphere, towards it on
  // the inner one.
  const glm::dvec3 d = p - centre_;
  const double len = glm::length(d);
  if (!(len > 0)) return glm::dvec3(0, 0, 1);
  return (len >= radius_ ? 1.0 : -1.0) * d / len;
}

Cube::Cube(const glm::dvec3& centre, double halfSide, double blur) : centre_(centre), half_(halfSide), blur_(blur) {}
double Cube::signedField(const glm::dvec3& p) const {
  // Exact box distance: outside, the length of the positive excess; inside, the largest
  // (least negative) excess, which is sharp along the medial planes.
  glm::dvec3 q = glm::abs(p - centre_) - glm::dvec3(half_);
  double outside = glm::length(glm::max(q, glm::dvec3(0.0)));
  double inside = std::min(std::max(q.x, std::max(q.y, q.z)), 0.0);
  return outside + inside;
}
double Cube::value(const glm::dvec3& p) const { return ctProfile(signedField(p), blur_); }
double Cube::distance(const glm::dvec3& p) const { return std::abs(signedField(p)); }

MarschnerLobb::MarschnerLobb(const glm::dvec3& centre, double halfExtent, double alpha, double fM)
    : centre_(centre), half_(halfExtent), alpha_(alpha), fM_(fM) {}

double MarschnerLobb::value(const glm::dvec3& p) const {
  glm::dvec3 x = (p - centre_) / half_;
  double r = std::hypot(x.x, x.y);
  double rhoR = std::cos(2 * kPi * fM_ * std::cos(kPi * r / 2));
  return (1 - std::sin(kPi * x.z / 2) + alpha_ * (1 + rhoR)) / (2 * (1 + alpha_));
}

glm::dvec3 MarschnerLobb::gradient(const glm::dvec3& p) const {
  const double e = 1e-4;
  return glm::dvec3(value(p + glm::dvec3(e, 0, 0)) - value(p - glm::dvec3(e, 0, 0)),
                    value(p + glm::dvec3(0, e, 0)) - value(p - glm::dvec3(0, e, 0)),
                    value(p + glm::dvec3(0, 0, e)) - value(p - glm::dvec3(0, 0, e))) /
         (2 * e);
}

double MarschnerLobb::signedField(const glm::dvec3& p) const {
  // Inside is where rho > 0.5; first-order distance estimate (rho - 0.5) / |grad rho|.
  glm::dvec3 g = gradient(p);
  double len = std::max(glm::length(g), 1e-9);
  return (0.5 - value(p)) / len;
}

double MarschnerLobb::distance(const glm::dvec3& p) const {
  // Damped Newton: steps capped at 1/20 of the half extent (one voxel at the classic 41^3), so a
  // start far from the surface (the box caps of a mesh) walks to it instead of jumping away.
  glm::dvec3 x = p;
  const double cap = half_ / 20.0;
  for (int it = 0; it < 60; ++it) {
    glm::dvec3 g = gradient(x);
    double g2 = glm::dot(g, g);
    if (g2 < 1e-18) break;
    glm::dvec3 step = (value(x) - 0.5) * g / g2;
    double len = glm::length(step);
    if (len > cap) step *= cap / len;
    x -= step;
    if (len < 1e-7) break;
  }
  return glm::length(x - p);
}

std::optional<double> firstSurfaceCrossing(const Shape& shape, const glm::dvec3& origin, const glm::dvec3& dir,
                                           double tMin, double tMax, double step) {
  double t0 = tMin;
  double s0 = shape.signedField(origin + t0 * dir);
  while (t0 < tMax) {
    double t1 = std::min(t0 + step, tMax);
    double s1 = shape.signedField(origin + t1 * dir);
    if ((s0 > 0) != (s1 > 0)) {
      double a = t0, b = t1, sa = s0;
      for (int it = 0; it < 50; ++it) {
        double m = 0.5 * (a + b);
        double sm = shape.signedField(origin + m * dir);
        if ((sm > 0) == (sa > 0)) {
          a = m;
          sa = sm;
        } else {
          b = m;
        }
      }
      return 0.5 * (a + b);
    }
    t0 = t1;
    s0 = s1;
  }
  return std::nullopt;
}

}  // namespace isopoint
