// The camera uniform block shared by all programs (share/shaders/camera.glsl): its std140 layout
// in C++ and the buffer the renderer writes once per frame.
#pragma once

#include <glm/glm.hpp>

#include "core/camera.h"
#include "gpu/objects.h"

namespace isopoint::gpu {

/// std140 layout of CameraBlock: vec3 + scalar pairs fill 16-byte rows.
struct CameraBlock {
  glm::mat4 viewProj;
  glm::vec3 eye;
  float tanHalf;
  glm::vec3 forward;
  float halfHeight;
  glm::vec3 right;
  int ortho;
  glm::vec3 up;
  float aspect;
  glm::vec2 viewportSize;
  float nearPlane;
  float farPlane;
};
static_assert(sizeof(CameraBlock) == 144, "CameraBlock must match the std140 layout of share/shaders/camera.glsl");

/// The binding point of CameraBlock in every program.
inline constexpr GLuint kCameraBlockBinding = 0;

/// The block's values for a camera.
[[nodiscard]] CameraBlock cameraBlock(const Camera& camera);

/// The uniform buffer holding the current frame's CameraBlock.
class CameraUniforms {
 public:
  CameraUniforms();
  /// Writes the camera and binds the buffer at kCameraBlockBinding.
  void update(const Camera& camera);
  /// Binds the buffer at kCameraBlockBinding (another renderer may have bound its own since).
  void bind() const;

 private:
  Buffer buffer_;
};

}  // namespace isopoint::gpu
