#include "core/camera.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <glm/gtc/matrix_transform.hpp>

namespace isopoint {

Camera::Camera(const CameraSpec& spec, const glm::dvec3& boxMin, const glm::dvec3& boxMax, int width, int height)
    : ortho_(spec.ortho), width_(width), height_(height) {
  if (width <= 0 || height <= 0) throw std::invalid_argument("image size must be positive");
  if (!(spec.distance > 0) || !std::isfinite(spec.distance)) throw std::invalid_argument("camera distance must be positive");
  if (!(spec.fovDeg > 0 && spec.fovDeg < 180)) throw std::invalid_argument("field of view must lie in (0, 180) degrees");
  const double deg = 3.14159265358979323846 / 180.0;
  glm::dvec3 centre = 0.5 * (boxMin + boxMax);
  double radius = std::max(0.5 * glm::length(boxMax - boxMin), 1e-6);
  double az = spec.azimuthDeg * deg, el = spec.elevationDeg * deg;
  glm::dvec3 toEye(std::cos(el) * std::sin(az), -std::cos(el) * std::cos(az), std::sin(el));
  forward_ = -toEye;
  glm::dvec3 worldUp(0, 0, 1);
  if (std::abs(glm::dot(worldUp, forward_)) > 0.999) worldUp = glm::dvec3(0, 1, 0);
  right_ = glm::normalize(glm::cross(forward_, worldUp));
  up_ = glm::cross(right_, forward_);
  if (!std::isfinite(spec.panX) || !std::isfinite(spec.panY)) throw std::invalid_argument("camera pan must be finite");
  // Panning moves the look-at point in the view plane: the depth range of the box is unchanged.
  eye_ = centre + spec.distance * radius * toEye + radius * (spec.panX * right_ + spec.panY * up_);
  tanHalf_ = std::tan(0.5 * spec.fovDeg * deg);
  halfHeight_ = spec.distance * radius * tanHalf_;
  double d = spec.distance * radius;
  far_ = d + 1.01 * radius;
  near_ = ortho_ ? std::max(d - 1.01 * radius, -far_) : std::max(d - 1.01 * radius, 1e-3 * radius);
  if (ortho_ && near_ < 0) near_ = 1e-3 * radius;
}

Ray Camera::ray(double x, double y) const {
  double aspect = double(width_) / double(height_);
  double nx = 2.0 * (x + 0.5) / width_ - 1.0;
  double ny = 1.0 - 2.0 * (y + 0.5) / height_;
  if (ortho_) {
    glm::dvec3 o = eye_ + nx * halfHeight_ * aspect * right_ + ny * halfHeight_ * up_;
    return {o, forward_};
  }
  glm::dvec3 dir = forward_ + nx * tanHalf_ * aspect * right_ + ny * tanHalf_ * up_;
  return {eye_, glm::normalize(dir)};
}

glm::dmat4 Camera::view() const { return glm::lookAt(eye_, eye_ + forward_, up_); }

glm::dmat4 Camera::projection() const {
  double aspect = double(width_) / double(height_);
  if (ortho_)
    return glm::ortho(-halfHeight_ * aspect, halfHeight_ * aspect, -halfHeight_, halfHeight_, near_, far_);
  return glm::perspective(2.0 * std::atan(tanHalf_), aspect, near_, far_);
}

double pixelScale(const Camera& camera, const glm::dvec3& p) {
  if (camera.ortho()) return 2.0 * camera.orthoHalfHeight() / camera.height();
  const double focal = 0.5 * camera.height() / camera.tanHalfFov();
  const double depth = std::max(camera.depth(p), camera.nearPlane());
  const double distance = std::max(glm::length(p - camera.eye()), depth);
  return depth * depth / (focal * distance);
}

}  // namespace isopoint
