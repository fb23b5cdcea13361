#include "core/patient_space.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace isopoint {

namespace {

// Columns orthonormalised in order (x kept, y made orthogonal to it, z their cross product with
// the sign of the input's z), so a right-handed input stays right-handed.
glm::dmat3 gramSchmidt(const glm::dmat3& d) {
  glm::dvec3 x = d[0], y = d[1];
  const double lx = glm::length(x);
  if (!(lx > 1e-9) || !std::isfinite(lx)) throw std::invalid_argument("the direction matrix has a zero or non-finite axis");
  x /= lx;
  y -= glm::dot(y, x) * x;
  const double ly = glm::length(y);
  if (!(ly > 1e-9)) throw std::invalid_argument("the direction matrix has parallel axes");
  y /= ly;
  glm::dvec3 z = glm::cross(x, y);
  const double along = glm::dot(z, d[2]);
  if (!(std::abs(along) > 1e-9)) throw std::invalid_argument("the direction matrix is singular");
  return glm::dmat3(x, y, along < 0 ? -z : z);
}

double angleDeg(const glm::dvec3& a, const glm::dvec3& b) {
  const double c = glm::dot(a, b) / (glm::length(a) * glm::length(b));
  return std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / 3.14159265358979323846;
}

void reverseX(Grid& grid) {
  const int nx = grid.dims.x;
  for (int k = 0; k < grid.dims.z; ++k)
    for (int j = 0; j < grid.dims.y; ++j) {
      float* row = grid.values.data() + grid.index(0, j, k);
      std::reverse(row, row + nx);
    }
}

}  // namespace

PatientPlacement placeInPatientSpace(Grid& grid) {
  const glm::dmat3 d = grid.directions;
  PatientPlacement out;
  out.shearDeg = std::max({std::abs(90.0 - angleDeg(d[0], d[1])), std::abs(90.0 - angleDeg(d[0], d[2])),
                           std::abs(90.0 - angleDeg(d[1], d[2]))});
  glm::dmat3 r = gramSchmidt(d);
  // p_patient = origin + D (p_scene - origin) for p_scene = origin + index * spacing.
  glm::dvec3 shift(0.0);
  if (glm::determinant(r) < 0) {
    // Voxel i' = nx - 1 - i: p_patient = origin + D F (p_scene - origin) + D (L, 0, 0), F = diag(-1, 1, 1).
    reverseX(grid);
    out.mirrored = true;
    r[0] = -r[0];
    shift = glm::normalize(d[0]) * (double(grid.dims.x - 1) * grid.spacing.x);
  }
  out.frame.rotation = r;
  out.frame.offset = grid.origin - r * grid.origin + shift;
  return out;
}

glm::dmat3 directionsFromCode(const std::string& code) {
  if (code.size() != 3) throw std::invalid_argument("orientation code '" + code + "' needs three letters (e.g. RAS, LPI)");
  glm::dmat3 d(0.0);
  bool used[3] = {false, false, false};
  for (int a = 0; a < 3; ++a) {
    const char c = char(std::toupper(static_cast<unsigned char>(code[std::size_t(a)])));
    const char* letters = "RLAPSI";
    const char* at = std::strchr(letters, c);
    if (!at || c == '\0') throw std::invalid_argument("orientation code '" + code + "': '" + std::string(1, code[std::size_t(a)]) + "' is not one of R L A P S I");
    const int index = int(at - letters), axis = index / 2;
    if (used[axis]) throw std::invalid_argument("orientation code '" + code + "' names the same patient axis twice");
    used[axis] = true;
    d[a][axis] = index % 2 == 0 ? 1.0 : -1.0;
  }
  return d;
}

}  // namespace isopoint
