#include "core/phantom.h"

#include <cmath>

#include "core/shapes.h"

namespace isopoint {

namespace {

struct Ellipsoid {
  glm::dvec3 centre;
  glm::dvec3 axes;
  double thetaDeg;  // rotation about z
  double density;
};

// Kak & Slaney, "Principles of Computerized Tomographic Imaging", 3D Shepp–Logan head, with the
// changes named in phantom.h (ellipsoid 2 shrunk for a thicker skull; the last three added).
constexpr Ellipsoid kEllipsoids[] = {
    {{0, 0, 0}, {0.69, 0.92, 0.90}, 0, 2.0},
    {{0, 0, 0}, {0.63, 0.86, 0.84}, 0, -0.98},
    {{-0.22, 0, -0.25}, {0.41, 0.16, 0.21}, 108, -0.02},
    {{0.22, 0, -0.25}, {0.31, 0.11, 0.22}, 72, -0.02},
    {{0, 0.35, -0.25}, {0.21, 0.25, 0.50}, 0, 0.02},
    {{0, 0.1, -0.25}, {0.046, 0.046, 0.046}, 0, 0.02},
    {{-0.08, -0.65, -0.25}, {0.046, 0.023, 0.02}, 0, 0.01},
    {{0.06, -0.65, -0.25}, {0.046, 0.023, 0.02}, 90, 0.01},
    {{0.06, -0.105, 0.625}, {0.056, 0.04, 0.1}, 90, 0.02},
    {{0, 0.1, 0.625}, {0.056, 0.056, 0.1}, 0, -0.02},
    {{-0.26, -0.86, 0.12}, {0.15, 0.14, 0.12}, 0, -1.0},   // right orbit
    {{0.26, -0.86, 0.12}, {0.15, 0.14, 0.12}, 0, -1.0},    // left orbit
    {{0, -0.90, -0.16}, {0.07, 0.14, 0.15}, 0, -1.0},      // nasal aperture
};

// First-order signed distance to the ellipsoid surface: (k^2 - 1) / |grad k^2|.
double ellipsoidSignedDistance(const Ellipsoid& e, const glm::dvec3& x) {
  double th = e.thetaDeg * 3.14159265358979323846 / 180.0;
  glm::dvec3 d = x - e.centre;
  glm::dvec3 r(std::cos(th) * d.x + std::sin(th) * d.y, -std::sin(th) * d.x + std::cos(th) * d.y, d.z);
  glm::dvec3 y = r / e.axes;
  double k2 = glm::dot(y, y);
  double gradLen = 2.0 * glm::length(y / e.axes);
  return gradLen > 1e-12 ? (k2 - 1.0) / gradLen : -glm::length(e.axes);
}

}  // namespace

double headPhantomHU(const glm::dvec3& x, double blur) {
  double rho = 0.0;
  for (const Ellipsoid& e : kEllipsoids) rho += e.density * ctProfile(ellipsoidSignedDistance(e, x), blur);
  // Cavities cut only bone: clamp so air stays air.
  return 1000.0 * (std::max(rho, 0.0) - 1.0);
}

}  // namespace isopoint
