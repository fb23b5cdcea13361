#include "core/camera.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <glm/gtc/matrix_transform.hpp>

namespace isopoint {

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

struct PresetName {
  ViewPreset view;
  const char* name;
  double azimuthDeg, elevationDeg;  // of the axis view in the orbit's angles
};
// toEye = (cos el sin az, -cos el cos az, sin el): azimuth 180 puts the eye at +y (anterior).
constexpr PresetName kPresets[] = {
    {ViewPreset::Auto, "auto", 0, 0},           {ViewPreset::Orbit, "orbit", 0, 0},
    {ViewPreset::Anterior, "anterior", 180, 0}, {ViewPreset::Posterior, "posterior", 0, 0},
    {ViewPreset::Left, "left", -90, 0},         {ViewPreset::Right, "right", 90, 0},
    {ViewPreset::Superior, "superior", 0, 90},  {ViewPreset::Inferior, "inferior", 0, -90},
};

const PresetName& preset(ViewPreset view) {
  for (const PresetName& p : kPresets)
    if (p.view == view) return p;
  return kPresets[1];
}

}  // namespace

std::optional<ViewPreset> parseViewPreset(const std::string& name) {
  for (const PresetName& p : kPresets)
    if (name == p.name) return p.view;
  return std::nullopt;
}

const char* viewPresetName(ViewPreset view) { return preset(view).name; }

CameraSpec resolveView(CameraSpec spec, bool patientSpace) {
  if (spec.view == ViewPreset::Auto) spec.view = patientSpace ? ViewPreset::Anterior : ViewPreset::Orbit;
  if (spec.view != ViewPreset::Orbit) {
    if (!spec.azimuthGiven) spec.azimuthDeg = 0;
    if (!spec.elevationGiven) spec.elevationDeg = 0;
  }
  spec.azimuthGiven = spec.elevationGiven = true;
  return spec;
}

double fittingDistance(const CameraSpec& spec, int width, int height) {
  const double aspect = double(std::max(width, 1)) / double(std::max(height, 1));
  const double tanHalf = std::tan(0.5 * spec.fovDeg * kDeg);
  if (spec.ortho) return std::max(1.0, 1.0 / aspect) / tanHalf;
  // The smaller of the vertical and horizontal half angles bounds the cone the sphere must fill.
  const double half = std::atan(tanHalf * std::min(1.0, aspect));
  return 1.0 / std::sin(half);
}

Camera::Camera(const CameraSpec& given, const glm::dvec3& boxMin, const glm::dvec3& boxMax, int width, int height,
               const glm::dmat3& frame)
    : ortho_(given.ortho), width_(width), height_(height) {
  if (width <= 0 || height <= 0) throw std::invalid_argument("image size must be positive");
  if (!(given.fovDeg > 0 && given.fovDeg < 180)) throw std::invalid_argument("field of view must lie in (0, 180) degrees");
  CameraSpec spec = given;
  if (spec.fitDistance) spec.distance = fittingDistance(spec, width, height);
  if (!(spec.distance > 0) || !std::isfinite(spec.distance)) throw std::invalid_argument("camera distance must be positive");
  const double deg = kDeg;
  glm::dvec3 centre = 0.5 * (boxMin + boxMax);
  double radius = std::max(0.5 * glm::length(boxMax - boxMin), 1e-6);
  // An unresolved Auto is the orbit; a named view adds its axis's angles to the given ones.
  const PresetName& base = preset(spec.view == ViewPreset::Auto ? ViewPreset::Orbit : spec.view);
  double az = (spec.azimuthDeg + base.azimuthDeg) * deg;
  double el = std::clamp(spec.elevationDeg + base.elevationDeg, -90.0, 90.0) * deg;
  // Angles and up are defined in the frame; the frame's transpose (its inverse) brings them to the
  // scene's axes, where the methods draw.
  const glm::dmat3 toScene = glm::transpose(frame);
  glm::dvec3 toEye = toScene * glm::dvec3(std::cos(el) * std::sin(az), -std::cos(el) * std::cos(az), std::sin(el));
  forward_ = -toEye;
  glm::dvec3 worldUp = toScene * glm::dvec3(0, 0, 1);
  if (std::abs(glm::dot(worldUp, forward_)) > 0.999) worldUp = toScene * glm::dvec3(0, 1, 0);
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
