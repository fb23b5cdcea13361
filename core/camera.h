// An orbit camera around a volume: the same rays for the CPU reference, the GPU slices and the
// error metrics.
#pragma once

#include <optional>
#include <string>

#include <glm/glm.hpp>

namespace isopoint {

/// Where the camera looks from. Orbit: the azimuth and elevation alone (0, 0 looks from -y towards
/// +y). The anatomical views are 3D Slicer's: the pure axis view from that side of the patient
/// (RAS: +x right, +y anterior, +z superior), superior up for the four side views and anterior up
/// for superior and inferior; the angles then orbit about that view. Auto: anterior for scenes with
/// a patient space, else the orbit (resolveView).
enum class ViewPreset { Auto, Orbit, Anterior, Posterior, Left, Right, Superior, Inferior };

/// "anterior" -> ViewPreset::Anterior ...; std::nullopt for an unknown name.
[[nodiscard]] std::optional<ViewPreset> parseViewPreset(const std::string& name);
[[nodiscard]] const char* viewPresetName(ViewPreset view);

/// What the user sets: angles in degrees, distance in bounding-sphere radii.
struct CameraSpec {
  double azimuthDeg = 30.0;    ///< about the frame's up (+z, superior); 0 looks from -y towards +y
  double elevationDeg = 20.0;  ///< above the xy plane
  double distance = 3.0;       ///< eye distance from the centre, in bounding-sphere radii
  double fovDeg = 30.0;        ///< vertical field of view (perspective)
  bool ortho = false;          ///< orthographic: same framing as perspective at this distance
  double panX = 0.0, panY = 0.0;  ///< look-at point moved along the view's right and up, in bounding radii
  /// The distance at which the bounding sphere just fits the image for this fov and aspect ratio
  /// (fittingDistance), in place of `distance`: the CLI's and the viewer's default.
  bool fitDistance = false;
  ViewPreset view = ViewPreset::Auto;
  /// Whether azimuth and elevation were given (--camera): a named view keeps them as offsets,
  /// otherwise it looks along its axis.
  bool azimuthGiven = false, elevationGiven = false;
};

/// Auto made definite for a scene with or without a patient space; a named view's angles become
/// its offsets (0, 0 unless given), so that the result resolves to itself.
[[nodiscard]] CameraSpec resolveView(CameraSpec spec, bool patientSpace);

/// Eye distance, in bounding radii, at which the bounding sphere touches the image's nearer edges
/// (perspective: 1 / sin of the smaller half angle; orthographic: the half height that holds it).
[[nodiscard]] double fittingDistance(const CameraSpec& spec, int width, int height);

/// A world-space ray.
struct Ray {
  glm::dvec3 origin;
  glm::dvec3 dir;  ///< unit length
};

/// A camera framed on a box, with an image size.
class Camera {
 public:
  /// `frame` turns the scene's axes into the frame the view and its up are defined in (a rotation:
  /// the patient-from-scene directions of a volume rendered in patient space); the camera's
  /// vectors are in the scene's axes.
  Camera(const CameraSpec& spec, const glm::dvec3& boxMin, const glm::dvec3& boxMax, int width, int height,
         const glm::dmat3& frame = glm::dmat3(1.0));
  /// Ray through the centre of pixel (x, y); y = 0 is the top row.
  [[nodiscard]] Ray ray(double x, double y) const;
  /// Eye-space depth of a world point along the view direction.
  [[nodiscard]] double depth(const glm::dvec3& p) const { return glm::dot(p - eye_, forward_); }
  [[nodiscard]] glm::dmat4 view() const;
  /// Projection with near and far planes that enclose the box.
  [[nodiscard]] glm::dmat4 projection() const;
  [[nodiscard]] glm::dvec3 eye() const { return eye_; }
  [[nodiscard]] glm::dvec3 forward() const { return forward_; }
  [[nodiscard]] glm::dvec3 up() const { return up_; }
  [[nodiscard]] glm::dvec3 right() const { return right_; }
  [[nodiscard]] bool ortho() const { return ortho_; }
  [[nodiscard]] int width() const { return width_; }
  [[nodiscard]] int height() const { return height_; }
  [[nodiscard]] double tanHalfFov() const { return tanHalf_; }
  /// Half height of the orthographic frame (world units).
  [[nodiscard]] double orthoHalfHeight() const { return halfHeight_; }
  [[nodiscard]] double nearPlane() const { return near_; }
  [[nodiscard]] double farPlane() const { return far_; }

 private:
  glm::dvec3 eye_, forward_, right_, up_;
  double tanHalf_, halfHeight_, near_, far_;
  bool ortho_;
  int width_, height_;
};

/// The object length whose projection is one pixel at p, minimised over directions (paper 000
/// eq. 1: g = (f + z)^2 / (f L), with f the focal length in pixels, f + z the depth along the view
/// direction and L the distance from the eye); constant for an orthographic camera.
[[nodiscard]] double pixelScale(const Camera& camera, const glm::dvec3& p);

}  // namespace isopoint
